#pragma once
// What every role (actor, replay, learner, evaluator) is given by whoever hosts it: the
// launcher's thread in embedded mode, or the role's own main in process mode.

#include <atomic>
#include <filesystem>

#include "proto/wire/participant.h"
#include "unthrottle/config.pb.h"

namespace unthrottle {

struct RoleContext {
  // Validated, with run_id and env.obs_dim / env.act_dim filled in.
  const config::RunConfig& config;
  wire::Participant& participant;
  // The run folder: checkpoints, snapshots, curves and logs go here.
  std::filesystem::path run_dir;
  // Set by the host (signal, launcher) to end the role; roles also stop on Control STOP.
  const std::atomic<bool>& stop;
};

}  // namespace unthrottle
