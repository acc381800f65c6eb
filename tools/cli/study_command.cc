#include "tools/cli/study_command.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "common/run_config.h"
#include "common/seconds.h"
#include "common/time_text.h"
#include "deploy/curve_file.h"
#include "deploy/sweep.h"
#include "tools/study/arms.h"
#include "tools/study/curves.h"
#include "tools/study/report.h"
#include "tools/study/study_spec.h"

namespace unthrottle::tools {

std::string DefaultStudyDir(const std::string& name) {
  return "studies/" + name + "-" + LocalTimeText("%Y%m%d-%H%M%S");
}

namespace {

// Appends this invocation to the study folder's record and sums the record.
void RecordInvocation(const std::filesystem::path& study_dir, const std::string& started,
                      size_t completed, size_t runs, StudyWallTime& wall) {
  const std::filesystem::path record = study_dir / kInvocationsFile;
  std::ofstream(record, std::ios::app)
      << "started " << started << " wall_s " << std::fixed << std::setprecision(1)
      << wall.this_invocation_s << " completed " << completed << " of " << runs << "\n";
  std::ifstream in(record);
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    std::istringstream fields(line);
    std::string started_word, stamp, wall_word;
    double seconds = 0;
    if (fields >> started_word >> stamp >> wall_word >> seconds && started_word == "started" &&
        wall_word == "wall_s" && seconds >= 0) {
      wall.all_invocations_s += seconds;
      ++wall.invocations;
    } else {
      spdlog::warn(
          "{}:{}: not an invocation record (\"started <UTC> wall_s <s> ...\"); left out of the "
          "study's wall time",
          record.string(), number);
    }
  }
}

}  // namespace

std::vector<deploy::SweepResult> RunStudySweep(const std::vector<deploy::SweepRun>& runs, int jobs,
                                               const std::atomic<bool>& interrupt,
                                               const std::filesystem::path& study_dir,
                                               StudyWallTime& wall) {
  deploy::SweepOptions sweep;
  sweep.jobs = jobs;
  sweep.progress = &std::cout;
  sweep.interrupt = &interrupt;
  const std::string started_utc = UtcTimeText("%Y-%m-%dT%H:%M:%SZ");
  const auto started = std::chrono::steady_clock::now();
  std::vector<deploy::SweepResult> results = deploy::RunSweep(runs, sweep);
  wall = StudyWallTime{};
  wall.this_invocation_s = Seconds(std::chrono::steady_clock::now() - started);
  const size_t completed = std::count_if(
      results.begin(), results.end(), [](const auto& result) { return result.outcome.completed; });
  RecordInvocation(study_dir, started_utc, completed, results.size(), wall);
  return results;
}

std::string FormatSweepTiming(const std::vector<deploy::SweepResult>& results,
                              const StudyWallTime& wall, int jobs) {
  std::ostringstream timing;
  timing << std::fixed << std::setprecision(1) << "\nwall time of the study: ";
  if (wall.invocations > 1) {
    timing << wall.all_invocations_s << " s over " << wall.invocations << " invocations (the last "
           << wall.this_invocation_s << " s), " << jobs << " parallel runs in the last\n";
  } else {
    timing << wall.this_invocation_s << " s on " << jobs << " parallel runs\n";
  }
  for (const auto& result : results) {
    const double run_wall_s = std::max(result.total_wall_s, result.outcome.wall_s);
    timing << "  " << std::left << std::setw(28) << result.run.label << std::right << std::setw(8)
           << std::setprecision(0) << result.run.config.total_steps() / std::max(1e-9, run_wall_s)
           << " steps/s  (" << std::setprecision(1) << run_wall_s << " s"
           << (result.start == deploy::SweepStart::kCompleted
                   ? ", completed by an earlier invocation"
               : result.start == deploy::SweepStart::kResumed ? ", over every launch: resumed"
                                                              : "")
           << ")\n";
  }
  return timing.str();
}

config::RunConfig ToyRunConfig(const std::string& arm, uint64_t seed, int64_t steps,
                               int64_t eval_every, const std::vector<std::string>& overrides) {
  config::RunConfig config;
  config.set_seed(seed);
  config.set_total_steps(steps);
  config.mutable_env()->set_name("double_integrator");
  config.mutable_replay()->set_learning_starts(1000);
  config.mutable_replay()->set_capacity(100000);
  config.mutable_eval()->set_eval_every(eval_every);
  auto& sac = *config.mutable_sac();
  sac.clear_hidden();
  sac.add_hidden(64);
  sac.add_hidden(64);
  sac.set_batch_size(256);
  if ((arm != "baseline" && arm != "gated" && arm != "ungated") || !study::ApplyArm(arm, sac))
    throw ConfigError("study: unknown arm \"" + arm + "\" (baseline, gated, ungated)");
  ApplyOverrides(overrides, config);
  return config;
}

void AddStudyOptions(CLI::App& command, StudyOptions& options) {
  command.add_option("name", options.name, "which study: toy")
      ->check(CLI::IsMember({"toy"}))
      ->capture_default_str();
  command.add_option("--studies", options.studies, "bypass arms, each compared with the baseline")
      ->delimiter(',')
      ->check(CLI::IsMember({"gated", "ungated"}))
      ->capture_default_str();
  command.add_option("--seeds", options.seeds, "paired seeds")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  command.add_option("--first-seed", options.first_seed, "first seed")->capture_default_str();
  command.add_option("--steps", options.steps, "environment steps per run")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  command.add_option("--eval-every", options.eval_every, "evaluation interval in steps")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  command.add_flag("--quick", options.quick,
                   "first look: 3 seeds, 12,000 steps, evaluation every 1,500");
  command.add_option("--out", options.out, "study folder (default: studies/<name>-<date>)");
  AddSweepOptions(command, options.jobs, options.overrides, options.verbose);
}

void AddSweepOptions(CLI::App& command, int& jobs, std::vector<std::string>& overrides,
                     bool& verbose) {
  command.add_option("--jobs", jobs, "runs in parallel (default: number of cores)");
  command.add_option("--set", overrides,
                     "override a field of every run, e.g. sac.backend=\"torch\"");
  command.add_flag("--verbose", verbose, "print the roles' logs (default: warnings only)");
}

int RunStudyCommand(StudyOptions options, const std::atomic<bool>& interrupt) {
  if (options.quick) {
    options.seeds = 3;
    options.steps = 12000;
    options.eval_every = 1500;
  }
  // Parallel runs' role logs interleave into noise; the progress lines say what matters.
  if (!options.verbose) spdlog::set_level(spdlog::level::warn);
  if (options.jobs <= 0) options.jobs = MachineCores();
  const std::filesystem::path study_dir =
      options.out.empty() ? DefaultStudyDir(options.name) : options.out;
  std::filesystem::create_directories(study_dir / "runs");

  study::StudySpec spec;
  spec.set_budget(options.steps);
  for (const auto& arm : options.studies) spec.add_bypass_arms(arm);
  study::SaveStudySpec(study_dir / study::kStudySpecFile, spec);

  std::vector<std::string> arms{study::kBaselineArm};
  arms.insert(arms.end(), options.studies.begin(), options.studies.end());
  std::vector<deploy::SweepRun> runs;
  std::vector<std::string> run_arms;  // parallel to runs
  for (int k = 0; k < options.seeds; ++k) {
    const uint64_t seed = options.first_seed + k;
    for (const auto& arm : arms) {
      deploy::SweepRun run;
      run.label = arm + " seed " + std::to_string(seed);
      run.config = ToyRunConfig(arm, seed, options.steps, options.eval_every, options.overrides);
      run.run_dir = study_dir / "runs" / (arm + "-s" + std::to_string(seed));
      runs.push_back(std::move(run));
      run_arms.push_back(arm);
    }
  }
  std::cout << "study " << options.name << ": " << runs.size() << " runs (" << options.seeds
            << " seeds x " << arms.size() << " arms, " << options.steps
            << " steps, evaluation every " << options.eval_every << "), " << options.jobs
            << " at a time, in " << study_dir.string() << std::endl;

  StudyWallTime wall;
  const std::vector<deploy::SweepResult> results =
      RunStudySweep(runs, options.jobs, interrupt, study_dir, wall);

  std::vector<study::CurvePoint> points;
  bool complete = true;
  for (size_t i = 0; i < results.size(); ++i) {
    if (!results[i].outcome.completed) {
      complete = false;
      continue;
    }
    // From curve.csv (10 significant digits) rather than the outcome, so that a run read back
    // or resumed by a later invocation gives the same points as one run whole.
    for (const auto& eval : deploy::ReadCurve(results[i].outcome.run_dir / "curve.csv").rows)
      points.push_back(study::CurvePointFromEval(runs[i].config.seed(), run_arms[i], eval));
  }
  if (!complete) {
    std::cout << "study interrupted: " << points.size()
              << " evaluation points of completed runs kept; no report written\n";
    if (!points.empty()) study::WriteCurves(study_dir / study::kCurvesFile, points);
    return 130;
  }
  study::WriteCurves(study_dir / study::kCurvesFile, points);
  const int status = study::RunReport(study_dir.string(), std::cout);

  const std::string timing = FormatSweepTiming(results, wall, options.jobs);
  std::cout << timing;
  std::ofstream(study_dir / "timing.txt") << timing;
  return status;
}

}  // namespace unthrottle::tools
