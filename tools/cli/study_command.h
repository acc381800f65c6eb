#pragma once
// `unthrottle study toy`: the published toy protocol (TOY.md) on the real distributed system:
// paired seeds, the baseline arm run once per seed and shared by the gated and the ungated
// study, runs in parallel up to the number of cores, then the report, CSV and figures.

#include <CLI/CLI.hpp>

#include <atomic>
#include <string>
#include <vector>

#include "unthrottle/config.pb.h"

namespace unthrottle::tools {

struct StudyOptions {
  std::string name = "toy";
  std::vector<std::string> studies = {"gated", "ungated"};
  int seeds = 10;
  int first_seed = 1;
  int64_t steps = 40000;
  int64_t eval_every = 2500;
  bool quick = false;  // 3 seeds, 12,000 steps, evaluation every 1,500
  int jobs = 0;        // 0: the number of cores
  std::string out;     // default: studies/<name>-<date>-<time>
  std::vector<std::string> overrides;  // applied to every run
  bool verbose = false;                // the roles' info logs (otherwise warnings only)
};

void AddStudyOptions(CLI::App& command, StudyOptions& options);
int RunStudyCommand(StudyOptions options, const std::atomic<bool>& interrupt);

// The configuration of one toy run: TOY.md's protocol for `arm` ("baseline", "gated",
// "ungated") and `seed`, then the overrides.
config::RunConfig ToyRunConfig(const std::string& arm, uint64_t seed, int64_t steps,
                               int64_t eval_every, const std::vector<std::string>& overrides);

}  // namespace unthrottle::tools
