#pragma once
// Runs many runs (a study's seeds and arms) in parallel, each in its own isolated run (its
// own run id, so its own DDS discovery tag and partition), at most `jobs` at a time, with a
// progress display: runs done, steps/s, time left.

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

struct SweepResult {
  SweepRun run;
  RunOutcome outcome;
};

// Runs every run; returns outcomes in the order given. Throws std::runtime_error naming the
// run that failed (the others are stopped first). Interrupted runs are returned incomplete.
std::vector<SweepResult> RunSweep(const std::vector<SweepRun>& runs, const SweepOptions& options);

}  // namespace unthrottle::deploy
