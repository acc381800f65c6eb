#include "learner/train_step.h"

#include <spdlog/spdlog.h>

#include <stdexcept>
#include <string>
#include <utility>

#include "learner/batch.h"
#include "proto/unthrottle/stats_keys.h"

namespace unthrottle::learner {

Trainer::Trainer(std::unique_ptr<LearnerBackend> backend, int batch_size)
    : backend_(std::move(backend)), batch_size_(batch_size) {}

void Trainer::TrainOrReject(const msg::SampleBatch& batch, LearnerCore& core) {
  const SacParams& params = backend_->params();
  try {
    const BatchView view = ViewSampleBatch(batch, params.obs_dim, params.act_dim, batch_size_);
    diagnostics_.Add(backend_->Update(view));
    core.CountTrained();
  } catch (const BatchError& error) {
    core.CountRejected();
    if (core.consecutive_rejections() > kMaxConsecutiveRejections)
      throw std::runtime_error("learner: " + std::to_string(core.consecutive_rejections()) +
                               " rejected batches in a row, the last for index " +
                               std::to_string(core.done()) + ": " + error.what());
    spdlog::error("learner: rejected the batch for index {} (no update applied): {}", core.done(),
                  error.what());
  }
}

const msg::PolicyWeights& Trainer::Weights(uint64_t version) {
  if (!exported_ || exported_->version() != version) exported_ = backend_->ExportPolicy(version);
  return *exported_;
}

msg::EvalSnapshot Trainer::Snapshot(uint64_t env_step, bool final, uint64_t update) {
  msg::EvalSnapshot snapshot;
  snapshot.set_env_step(env_step);
  snapshot.set_update(update);
  snapshot.set_final(final);
  *snapshot.mutable_weights() = Weights(update);
  return snapshot;
}

void Trainer::AddStats(const LearnerCore& core, const CheckpointWriter& checkpoints,
                       uint64_t weights_version, double interval_s, msg::Stats& stats) {
  core.AddStats(stats);
  auto& values = *stats.mutable_values();
  values[stats::kUpdatesPerS] =
      interval_s > 0 ? static_cast<double>(core.trained() - trained_at_last_stats_) / interval_s
                     : 0.0;
  values[stats::kWeightsVersion] = static_cast<double>(weights_version);
  values["checkpoints"] = static_cast<double>(checkpoints.written());
  values["checkpoint_failures"] = static_cast<double>(checkpoints.failures());
  values["log_alpha"] = backend_->log_alpha();
  diagnostics_.Flush(values);
  trained_at_last_stats_ = core.trained();
}

}  // namespace unthrottle::learner
