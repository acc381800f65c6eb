#pragma once
// Learner checkpoints on disk: one ckpt::Checkpoint protobuf per file, written atomically
// (a temporary file beside it, flushed to disk, then renamed over the target), so a reader
// sees the previous whole checkpoint or the new whole one, never half of one.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <utility>

#include "learner/backend.h"
#include "learner/learner_core.h"
#include "unthrottle/checkpoint.pb.h"
#include "unthrottle/config.pb.h"
#include "unthrottle/messages.pb.h"

namespace unthrottle::learner {

// A checkpoint that cannot be read, written or loaded; what() names the file or the tensor.
class CheckpointError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Creates missing parent folders. Throws CheckpointError naming the path on failure; the
// previous file at `path`, if any, is then untouched.
void WriteCheckpointFile(const ckpt::Checkpoint& checkpoint, const std::filesystem::path& path);

// Throws CheckpointError naming the path when it is missing, unreadable or not a checkpoint.
ckpt::Checkpoint ReadCheckpointFile(const std::filesystem::path& path);

// The acting policy `checkpoint` holds, as the backend that wrote it publishes it
// (LearnerBackend::ExportPolicy, the weights actors and the evaluator act with): its "actor."
// parameters with the prefix dropped, its spaces, version = its updates. Throws
// std::invalid_argument when it has no actor parameter.
msg::PolicyWeights ActingPolicy(const ckpt::Checkpoint& checkpoint);

// A run's checkpoints: <run_dir>/checkpoints/learner-<k>.ckpt, k = request indices done.
std::filesystem::path CheckpointFolder(const std::filesystem::path& run_dir);
std::filesystem::path CheckpointPath(const std::filesystem::path& run_dir, uint64_t k);
// The k of a learner-<k>.ckpt name; nullopt for another name.
std::optional<uint64_t> CheckpointIndex(const std::filesystem::path& path);

// The run's newest checkpoint that reads: the one with the largest k (unreadable ones are
// logged and skipped); nullopt when there is none. Cost: reads files until one parses.
std::optional<std::filesystem::path> NewestCheckpoint(const std::filesystem::path& run_dir);

// The checkpoint a restarted or resumed learner of the run `config` continues from: the newest
// in run_dir (NewestCheckpoint); nullopt, with a warning, when there is none. One of the
// earlier layout without request_index takes it from its name. Throws CheckpointError naming
// the file when it is of another run or has more indices done than the run has updates.
std::optional<ckpt::Checkpoint> LoadCheckpointToRestore(const std::filesystem::path& run_dir,
                                                        const config::RunConfig& config);

// The learner's checkpoint after core.done() indices: the backend's networks and optimisers,
// the core's position (request_index, env_steps) and the snapshots it still holds for the
// evaluator, and the run's `config` (a resumed run checks whose checkpoint it is).
ckpt::Checkpoint AssembleCheckpoint(const LearnerBackend& backend, const LearnerCore& core,
                                    const config::RunConfig& config);

// Writes a run's learner checkpoints, as the learner role and serial mode both do: one per
// index (CheckpointPath(run_dir, core.done())). A failed write is logged and counted, and
// the run goes on: its results matter more than one checkpoint. Cost: one AssembleCheckpoint
// and one durable file write per checkpoint.
class CheckpointWriter {
 public:
  // `written_at`: the index of a checkpoint the run already holds (a restored learner's).
  explicit CheckpointWriter(std::filesystem::path run_dir,
                            std::optional<uint64_t> written_at = std::nullopt)
      : run_dir_(std::move(run_dir)), written_at_(written_at) {}

  // Checkpoint core.done(), unless that one was written already and not `force`. True when
  // it wrote one.
  bool Write(const LearnerBackend& backend, const LearnerCore& core,
             const config::RunConfig& config, bool force = false);

  uint64_t written() const { return written_; }
  uint64_t failures() const { return failures_; }

 private:
  const std::filesystem::path run_dir_;
  std::optional<uint64_t> written_at_;
  uint64_t written_ = 0;
  uint64_t failures_ = 0;
};

}  // namespace unthrottle::learner
