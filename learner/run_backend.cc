#include "learner/run_backend.h"

#include <spdlog/spdlog.h>

#include <stdexcept>
#include <string>

#include "learner/checkpoint_file.h"

namespace unthrottle::learner {

std::unique_ptr<LearnerBackend> MakeRunBackend(const config::RunConfig& config,
                                               const std::optional<ckpt::Checkpoint>& restored) {
  if (!config.env().has_obs_dim() || !config.env().has_act_dim())
    throw std::invalid_argument(
        "env.obs_dim and env.act_dim must be set (the launcher fills them from the "
        "environment into the run folder's config)");
  auto backend = MakeLearnerBackend(config.env().obs_dim(), config.env().act_dim(), config.sac(),
                                    config.seed());
  if (restored) {
    backend->LoadCheckpoint(*restored);
    return backend;
  }
  if (!config.sac().has_warm_start() || config.sac().warm_start().empty()) return backend;
  const std::string& path = config.sac().warm_start();
  const ckpt::Checkpoint checkpoint = ReadCheckpointFile(path);
  try {
    backend->LoadCheckpoint(checkpoint);
  } catch (const CheckpointError& error) {
    throw CheckpointError(path + ": " + error.what());
  }
  spdlog::info("learner: warm start from {} ({} updates, log_alpha {})", path, checkpoint.updates(),
               checkpoint.log_alpha());
  return backend;
}

}  // namespace unthrottle::learner
