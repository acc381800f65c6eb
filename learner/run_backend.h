#pragma once
// The learner backend a run starts from: the one sac.backend names, for the run's spaces and
// seed, warm-started from sac.warm_start when set. The learner role builds it this way when
// it does not restore a checkpoint, and serial mode (deploy/serial_host.h) always does.

#include <memory>

#include "learner/backend.h"
#include "unthrottle/config.pb.h"

namespace unthrottle::learner {

// Throws std::invalid_argument when env.obs_dim / act_dim are unset (the launcher fills them
// in) or a sac field is bad, CheckpointError naming the file when the warm start does not load.
std::unique_ptr<LearnerBackend> MakeRunBackend(const config::RunConfig& config);

}  // namespace unthrottle::learner
