#pragma once
// The learner's training side, the same wherever it runs (the learner role,
// learner_service.h, and serial mode, deploy/serial_host.h): the backend, the gradient step on
// each index's batch or its rejection, the policy exported for the current version, and the
// learner's stats. Both call TrainOrReject between LearnerCore::TakeNext and FinishIndex.
//
// Cost: TrainOrReject one LearnerBackend::Update; Weights one ExportPolicy per version; the
// rest O(size of the stats). Not thread-safe.

#include <cstdint>
#include <memory>
#include <optional>

#include "learner/backend.h"
#include "learner/checkpoint_file.h"
#include "learner/diagnostics.h"
#include "learner/learner_core.h"
#include "unthrottle/messages.pb.h"

namespace unthrottle::learner {

class Trainer {
 public:
  // More rejections in a row than this end the role (a replay that serves only garbage).
  static constexpr int kMaxConsecutiveRejections = 16;

  // `batch_size`: sac.batch_size, the rows every batch must have.
  Trainer(std::unique_ptr<LearnerBackend> backend, int batch_size);

  // Trains on `batch`, the batch of index core.done(): counts it trained
  // (LearnerCore::CountTrained) and keeps the update's diagnostics for the stats. A batch whose
  // sizes do not fit the backend's spaces and batch_size, or that holds a non-finite value or
  // a bad flag (ViewSampleBatch's BatchError), is rejected instead: no gradient step, counted
  // (CountRejected) and logged, and the index counts as done all the same (learner_service.h
  // says why). Throws std::runtime_error, naming the last, after more than
  // kMaxConsecutiveRejections in a row.
  void TrainOrReject(const msg::SampleBatch& batch, LearnerCore& core);

  // The actor's weights as version `version` (the updates done in this run, so a version names
  // one set of weights), exported once per version.
  const msg::PolicyWeights& Weights(uint64_t version);
  // An evaluation snapshot of Weights(update) for environment step `env_step`.
  msg::EvalSnapshot Snapshot(uint64_t env_step, bool final, uint64_t update);

  // Puts the learner's stats into `stats`: the core's (LearnerCore::AddStats), updates per
  // second over the `interval_s` since the previous call, `weights_version` (the newest
  // published), the checkpoints written and failed, log_alpha, and the mean diagnostics of the
  // updates since the previous call.
  void AddStats(const LearnerCore& core, const CheckpointWriter& checkpoints,
                uint64_t weights_version, double interval_s, msg::Stats& stats);

  LearnerBackend& backend() { return *backend_; }
  const LearnerBackend& backend() const { return *backend_; }

 private:
  std::unique_ptr<LearnerBackend> backend_;
  const int batch_size_;
  std::optional<msg::PolicyWeights> exported_;
  DiagnosticsAggregator diagnostics_;
  uint64_t trained_at_last_stats_ = 0;
};

}  // namespace unthrottle::learner
