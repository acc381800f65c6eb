#pragma once
// Runs many runs (a study's seeds and arms) in parallel, each in its own isolated run (its
// own run id, so its own DDS discovery tag and partition), at most `jobs` at a time, with a
// progress display: runs done, steps/s, time left.
//
// A sweep continues where an earlier one over the same folders stopped: a run whose folder
// holds it complete (the curve's final evaluation) is read back, not run again; one that was
// cut (an interrupted sweep suspends its runs) or killed continues from its resume state
// (deploy/run_folder.h). "Holds it" means the folder's config.txtpb is this run's
// configuration, the run id and the learner's thread count aside (results do not depend on
// it); a folder holding another configuration's run is an error naming the folder and the
// difference, never silently reused or overwritten.

#include <atomic>
#include <filesystem>
#include <functional>
#include <ostream>
#include <string>
#include <vector>

#include "deploy/launcher.h"

namespace unthrottle::deploy {

struct SweepRun {
  std::string label;  // shown in progress and errors, e.g. "seed 3 gated"
  config::RunConfig config;
  std::filesystem::path run_dir;
};

struct SweepOptions {
  int jobs = 1;
  // Progress lines go here (every few seconds); null for none.
  std::ostream* progress = nullptr;
  const std::atomic<bool>* interrupt = nullptr;
};

enum class SweepStart {
  kFresh,      // started from nothing
  kResumed,    // continued from its resume state
  kCompleted,  // complete before this sweep; read back (outcome.curve, run_dir, completed)
};

struct SweepResult {
  SweepRun run;
  RunOutcome outcome;
  SweepStart start = SweepStart::kFresh;
  // Over every launch of the run (run_info.txt's launch_wall_s lines), earlier sweeps included.
  double total_wall_s = 0;
};

// Runs every run; returns outcomes in the order given. Throws std::runtime_error naming the
// run that failed (the others are stopped first). Interrupted runs are returned incomplete.
std::vector<SweepResult> RunSweep(const std::vector<SweepRun>& runs, const SweepOptions& options);

}  // namespace unthrottle::deploy
