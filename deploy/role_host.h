#pragma once
// Where the roles of one run live: threads of this process (embedded) or child processes.
// The launcher's watch loop is the same for both.

#include <filesystem>
#include <memory>
#include <string>

#include "unthrottle/config.pb.h"

namespace unthrottle::deploy {

class RoleHost {
 public:
  virtual ~RoleHost() = default;
  // Starts replay, learner, evaluator and the actors. Throws if one cannot start.
  virtual void Start() = 0;
  // Called about every 100 ms: throws std::runtime_error naming a role that failed beyond
  // repair; restarts a crashed actor where the host can.
  virtual void Check() = 0;
  // Ends every role: asks first (the launcher has published Control STOP), forces after
  // `grace_s`. Never throws.
  virtual void Stop(double grace_s) = 0;
  virtual int actor_restarts() const = 0;
};

struct HostSetup {
  const config::RunConfig& config;  // resolved
  std::filesystem::path run_dir;
  std::filesystem::path bin_dir;  // process mode
  int max_actor_restarts = 5;
};

std::unique_ptr<RoleHost> MakeEmbeddedHost(const HostSetup& setup);
std::unique_ptr<RoleHost> MakeProcessHost(const HostSetup& setup);

}  // namespace unthrottle::deploy
