#pragma once
// The learner backend a run starts from: the one sac.backend names, for the run's spaces and
// seed, with the state of `restored` (a restarted or resumed learner's checkpoint) or else
// warm-started from sac.warm_start when set. The learner role and serial mode
// (deploy/serial_host.h) both build it here.

#include <memory>
#include <optional>

#include "learner/backend.h"
#include "unthrottle/checkpoint.pb.h"
#include "unthrottle/config.pb.h"

namespace unthrottle::learner {

// Throws std::invalid_argument when env.obs_dim / act_dim are unset (the launcher fills them
// in) or a sac field is bad, CheckpointError naming the file when the warm start does not load.
std::unique_ptr<LearnerBackend> MakeRunBackend(
    const config::RunConfig& config,
    const std::optional<ckpt::Checkpoint>& restored = std::nullopt);

}  // namespace unthrottle::learner
