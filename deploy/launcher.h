#pragma once
// Starts one run: replay, learner, N actors and the evaluator, in embedded mode (threads of
// this process, one DDS participant each, over the same topics) or process mode (one process
// per role, each role's executable also startable by hand). Watches the roles and stops
// everything once the final evaluation is in, or when a role fails beyond repair. Serial
// mode runs the same parts as one loop on the caller's thread instead (serial_host.h).
//
// Interrupt (Ctrl-C, SIGTERM to `unthrottle run`): the launcher publishes Control SUSPEND, the
// learner cuts the run at a consistent point (deploy/run_folder.h "resume state"), every role
// writes its state and ends, and the run is reported suspended: LaunchOptions::resume (the
// CLI's `run --resume DIR`) continues it.
//
// Faults (process mode). A role that ends before the run is done is restarted with
// --restore, at most max_restarts times per role, and the fault goes into RunOutcome::faults,
// <run_dir>/faults.txt and the log:
// - actor: continues from the replay's credit (and from its saved state where that fits);
// - evaluator: reads the curve back and goes on; the learner publishes again every snapshot
//   it has no result for, so none is missed;
// - learner: from its newest checkpoint (sac.checkpoint_every sets how much is redone); the
//   replay serves the indices after it again, from a second sampler stream;
// - replay: from its newest complete snapshot (replay.snapshot_every_s sets how old that
//   is); the actors send again what it lacks from their resend logs, the learner asks again
//   for its outstanding requests, and indices the learner did meanwhile count as served.
// A role that exits cleanly mid-run is judged a few seconds later: by then a learner's cut
// (every role stopped by one signal) makes it part of a suspend, not a fault. A role whose
// stats stay silent for heartbeat_timeout_s while its process lives is killed and restarted.
// Beyond max_restarts, or in embedded mode, a failed role ends the run with an error that
// names it, its log, and `unthrottle run --resume` as the way to continue. So does a Control
// STOP from a role (the replay's when it takes the learner for lost, the learner's when it
// takes the replay for lost: replay/replay_service.h, learner/learner_service.h): its reason
// is the error.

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
  // Environment steps the actors have taken so far, summed over actors (embedded and process
  // mode read them off the actors' stats, about once a second, and episode ends:
  // common/actor_step_tally.h); the budget once the final evaluation is in.
  uint64_t env_steps = 0;
  uint64_t total_steps = 0;  // the run's budget
  double steps_per_s = 0;    // since the run (this launch of it) started
  double elapsed_s = 0;
  std::optional<msg::EvalResult> last_eval;
};

struct LaunchOptions {
  config::RunConfig config;  // as the user wrote it; resolved by the launcher
  // Empty: <config.output_dir>/<run id>. Required with `resume`.
  std::filesystem::path run_dir;
  // Continue the suspended (or killed) run in run_dir from its resume state; `config` is
  // ignored (the run's own config.txtpb is used).
  bool resume = false;
  // With `resume`: the run's configuration as LoadRunForResume(run_dir) returned it, from a
  // caller that checked the folder already; used instead of reading it again. Unset: the
  // launcher calls LoadRunForResume.
  std::optional<config::RunConfig> resume_config;
  // Called about once a second and after every evaluation, from the launcher's thread.
  std::function<void(const RunProgress&)> on_progress;
  // Set by a signal handler (Ctrl-C) or a caller: the run is suspended for --resume.
  const std::atomic<bool>* interrupt = nullptr;
  // Runs sharing this machine at once (a sweep's jobs): sac.num_threads = 0 gives the
  // learner its share of the cores (ResolveLearnerThreads).
  int parallel_runs = 1;
  // Process mode: where the role executables are (default: beside this executable).
  std::filesystem::path bin_dir;
  // Process mode: restarts of one role before the run is given up.
  int max_restarts = 5;
  // Process mode: a role whose stats stop for this long is taken for hung.
  double heartbeat_timeout_s = 30;
};

// One fault during a run and what the launcher did about it.
struct FaultEvent {
  double at_s = 0;     // since this launch started
  std::string role;    // "learner", "actor/0"
  std::string what;    // "was killed by signal 9"
  std::string action;  // "restarted from learner-400.ckpt"
};

struct RunOutcome {
  std::string run_id;
  std::filesystem::path run_dir;
  // In evaluation order, the final one last; a resumed run's earlier evaluations first, as
  // curve.csv has them (10 significant digits).
  std::vector<msg::EvalResult> curve;
  bool completed = false;  // the final evaluation is in
  // Cut for --resume (interrupted, or every role stopped by a signal): each role wrote its
  // resume state after `cut_update` updates.
  bool suspended = false;
  uint64_t cut_update = 0;
  double wall_s = 0;
  int actor_restarts = 0;
  std::vector<FaultEvent> faults;
  // The last stats message of every sender ("replay", "learner", "actor/0", ...); each role
  // publishes one on its way out, so these are its final counters.
  std::map<std::string, msg::Stats> final_stats;
};

// Runs to completion, suspension or interrupt. Throws std::runtime_error naming the role that
// failed and where its log is; the other roles are stopped first. Throws ConfigError or
// std::runtime_error when a run to resume is not resumable.
RunOutcome LaunchRun(const LaunchOptions& options);

// "  +12.3 s learner: was killed by signal 9; restarted from learner-400.ckpt"
std::string FormatFault(const FaultEvent& fault);

}  // namespace unthrottle::deploy
