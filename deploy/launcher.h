#pragma once
// Starts one run: replay, learner, N actors and the evaluator, in embedded mode (threads of
// this process, one DDS participant each, over the same topics) or process mode (one process
// per role, each role's executable also startable by hand). Watches the roles, restarts a
// crashed actor (process mode), and stops everything once the final evaluation is in, on
// interrupt, or when a role fails.

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "unthrottle/config.pb.h"
#include "unthrottle/messages.pb.h"

namespace unthrottle::deploy {

struct RunProgress {
  std::string run_id;
  uint64_t env_steps = 0;    // environment steps collected, over all actors
  uint64_t total_steps = 0;  // the run's budget
  double steps_per_s = 0;    // since the run started
  double elapsed_s = 0;
  std::optional<msg::EvalResult> last_eval;
};

struct LaunchOptions {
  config::RunConfig config;  // as the user wrote it; resolved by the launcher
  // Empty: <config.output_dir>/<run id>.
  std::filesystem::path run_dir;
  // Called about once a second and after every evaluation, from the launcher's thread.
  std::function<void(const RunProgress&)> on_progress;
  // Set by a signal handler (Ctrl-C): the run is stopped cleanly and reported incomplete.
  const std::atomic<bool>* interrupt = nullptr;
  // Process mode: where the role executables are (default: beside this executable).
  std::filesystem::path bin_dir;
  // Process mode: how often a crashed actor is restarted before the run is given up.
  int max_actor_restarts = 5;
};

struct RunOutcome {
  std::string run_id;
  std::filesystem::path run_dir;
  std::vector<msg::EvalResult> curve;  // in evaluation order, the final one last
  bool completed = false;              // false when interrupted
  double wall_s = 0;
  int actor_restarts = 0;
  // The last stats message of every sender ("replay", "learner", "actor/0", ...); each role
  // publishes one on its way out, so these are its final counters.
  std::map<std::string, msg::Stats> final_stats;
};

// Runs to completion (or interrupt). Throws std::runtime_error naming the role that failed
// and where its log is; the other roles are stopped first.
RunOutcome LaunchRun(const LaunchOptions& options);

}  // namespace unthrottle::deploy
