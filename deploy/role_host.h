#pragma once
// Where the roles of one run live: threads of this process (embedded) or child processes.
// The launcher's watch loop is the same for both; what to do when a role ends is its call.

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "unthrottle/config.pb.h"

namespace unthrottle::deploy {

// A role that ended: "replay", "learner", "evaluator", "actor/<i>".
struct RoleExit {
  std::string role;
  bool clean = false;         // returned normally / exited with status 0
  std::string how;            // "exited with status 1", "was killed by signal 9", "failed: ..."
  std::filesystem::path log;  // process mode: the role's log; empty otherwise
};

class RoleHost {
 public:
  virtual ~RoleHost() = default;
  // Starts replay, learner, evaluator and the actors (restoring their state from the run
  // folder when HostSetup::restore). Throws if one cannot start.
  virtual void Start() = 0;
  // The roles that ended since the last call.
  virtual std::vector<RoleExit> Reap() = 0;
  // Whether Restart works here (process mode).
  virtual bool CanRestart() const = 0;
  // Starts an ended role again, restoring its state from the run folder. Throws if it
  // cannot start.
  virtual void Restart(const std::string& role) = 0;
  // Ends a running role at once, without asking (a hung one); Reap reports it. No effect
  // where roles cannot be killed (embedded).
  virtual void Kill(const std::string& role) = 0;
  // Roles still running.
  virtual int Running() const = 0;
  // Whether `role` is one of this run's roles and running.
  virtual bool IsRunning(const std::string& role) const = 0;
  // Ends every role: asks first (the launcher has published Control STOP), forces after
  // `grace_s`. Never throws.
  virtual void Stop(double grace_s) = 0;
};

struct HostSetup {
  const config::RunConfig& config;  // resolved
  std::filesystem::path run_dir;
  std::filesystem::path bin_dir;  // process mode
  bool restore = false;           // a resumed run: every role starts from its saved state
};

std::unique_ptr<RoleHost> MakeEmbeddedHost(const HostSetup& setup);
std::unique_ptr<RoleHost> MakeProcessHost(const HostSetup& setup);

}  // namespace unthrottle::deploy
