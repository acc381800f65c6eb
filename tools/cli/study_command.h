#pragma once
// `unthrottle study toy`: the published toy protocol (docs/TOY.md) on the real distributed system:
// paired seeds, the baseline arm run once per seed and shared by the gated and the ungated
// study, runs in parallel up to the number of cores, then the report, CSV and figures.

#include <CLI/CLI.hpp>
#include <atomic>
#include <filesystem>
#include <string>
#include <vector>

#include "deploy/sweep.h"
#include "unthrottle/config.pb.h"

namespace unthrottle::tools {

struct StudyOptions {
  std::string name = "toy";
  std::vector<std::string> studies = {"gated", "ungated"};
  int seeds = 10;
  int first_seed = 1;
  int64_t steps = 40000;
  int64_t eval_every = 2500;
  bool quick = false;                  // 3 seeds, 12,000 steps, evaluation every 1,500
  int jobs = 0;                        // 0: the number of cores
  std::string out;                     // default: studies/<name>-<date>-<time>
  std::vector<std::string> overrides;  // applied to every run
  bool verbose = false;                // the roles' info logs (otherwise warnings only)
};

void AddStudyOptions(CLI::App& command, StudyOptions& options);

// The options every study shares: --jobs (runs in parallel), --set (an override of every
// run) and --verbose (the roles' logs).
void AddSweepOptions(CLI::App& command, int& jobs, std::vector<std::string>& overrides,
                     bool& verbose);
int RunStudyCommand(StudyOptions options, const std::atomic<bool>& interrupt);

// "studies/<name>-<yyyymmdd-hhmmss>", the default folder of a study.
std::string DefaultStudyDir(const std::string& name);

// A study's wall time: this invocation's and, since a study interrupted with Ctrl-C continues
// when run again, that of every invocation on the same study folder, which keeps one line per
// invocation in `kInvocationsFile` ("started <UTC> wall_s <s> completed <n> of <runs>").
struct StudyWallTime {
  double this_invocation_s = 0;
  double all_invocations_s = 0;  // this one included
  int invocations = 0;
};
inline constexpr char kInvocationsFile[] = "invocations.txt";

// Runs a study's runs `jobs` at a time, progress on stdout, and adds this invocation to
// `study_dir`'s invocation record (a line of it that does not parse is named in a warning and
// left out of the sum; the record never stops a study).
std::vector<deploy::SweepResult> RunStudySweep(const std::vector<deploy::SweepRun>& runs, int jobs,
                                               const std::atomic<bool>& interrupt,
                                               const std::filesystem::path& study_dir,
                                               StudyWallTime& wall);

// The timing of a study's runs: the study's wall time (over every invocation when there were
// several), then steps/s and seconds of each run.
std::string FormatSweepTiming(const std::vector<deploy::SweepResult>& results,
                              const StudyWallTime& wall, int jobs);

// The configuration of one toy run: docs/TOY.md's protocol for `arm` ("baseline", "gated",
// "ungated") and `seed`, then the overrides.
config::RunConfig ToyRunConfig(const std::string& arm, uint64_t seed, int64_t steps,
                               int64_t eval_every, const std::vector<std::string>& overrides);

}  // namespace unthrottle::tools
