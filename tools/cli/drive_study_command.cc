#include "tools/cli/drive_study_command.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <iomanip>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <utility>

#include "common/run_config.h"
#include "deploy/curve_file.h"
#include "deploy/launcher.h"
#include "deploy/run_folder.h"
#include "deploy/sweep.h"
#include "learner/checkpoint_file.h"
#include "tools/cli/study_command.h"
#include "tools/study/arms.h"
#include "tools/study/drive_curves.h"
#include "tools/study/drive_plan.h"
#include "tools/study/drive_report.h"
#include "tools/study/report.h"
#include "tools/study/text_file.h"
#include "tools/study/text_proto.h"
#include "tools/study/training_stats.h"

namespace unthrottle::tools {
namespace {

constexpr double kProgressEvery_s = 30;

// The configuration of the run to continue in `run_dir` (LoadRunForResume's), nullopt when
// there is none. Saved state that cannot be resumed throws (LoadRunForResume names the
// problem) rather than being started afresh, which would remove it.
std::optional<config::RunConfig> Resumable(const std::filesystem::path& run_dir) {
  if (!deploy::HoldsSavedState(run_dir)) return std::nullopt;
  return deploy::LoadRunForResume(run_dir);
}

// One line about every kProgressEvery_s seconds: a warm run takes hours.
std::function<void(const deploy::RunProgress&)> ProgressPrinter() {
  auto last = std::make_shared<double>(-kProgressEvery_s);
  return [last](const deploy::RunProgress& progress) {
    if (progress.elapsed_s - *last < kProgressEvery_s) return;
    *last = progress.elapsed_s;
    std::cout << "drive-warm: " << progress.env_steps << "/" << progress.total_steps << " steps, "
              << std::fixed << std::setprecision(0) << progress.steps_per_s << " steps/s";
    if (progress.last_eval) {
      const auto& metrics = progress.last_eval->metrics();
      std::cout << ", held-out success " << std::setprecision(3)
                << (metrics.count("success_rate") ? metrics.at("success_rate") : NAN) << " at "
                << progress.last_eval->env_step();
    }
    std::cout << std::endl;
  };
}

void SummarizeWarmRun(const std::filesystem::path& warm_dir) {
  const std::filesystem::path run_dir = warm_dir / kWarmRunFolder;
  const config::RunConfig config = LoadRunConfig((run_dir / "config.txtpb").string());
  const std::optional<msg::EvalResult> final_eval = deploy::FinalEvaluation(run_dir);
  if (!final_eval)
    throw std::runtime_error(run_dir.string() + "/curve.csv has no final evaluation");
  const std::optional<std::filesystem::path> newest = learner::NewestCheckpoint(run_dir);
  if (!newest) throw std::runtime_error(run_dir.string() + "/checkpoints holds no checkpoint");
  const ckpt::Checkpoint checkpoint = learner::ReadCheckpointFile(*newest);
  const std::filesystem::path copy = warm_dir / kWarmCheckpointFile;
  std::filesystem::copy_file(*newest, copy, std::filesystem::copy_options::overwrite_existing);

  study::WarmCheckpoint warm;
  // Relative, so that the folder can be moved or shipped (ReadWarmSummary).
  warm.set_path(kWarmCheckpointFile);
  warm.set_log_alpha(checkpoint.log_alpha());
  warm.set_env_steps(static_cast<int64_t>(checkpoint.env_steps()));
  warm.set_traffic_density(config.env().drive().traffic_density());
  warm.set_eval_episodes(static_cast<int32_t>(config.env().drive().eval_num_scenarios()));
  for (const auto& [name, value] : final_eval->metrics()) (*warm.mutable_held_out())[name] = value;
  for (int size : HiddenSizes(config.sac())) warm.add_hidden(size);
  study::WriteTextProto(warm_dir / kWarmSummaryFile, warm);
}

}  // namespace

std::filesystem::path DefaultWarmConfig() {
  return std::filesystem::path(UNTHROTTLE_STUDY_CONFIG_DIR) / "drive_warm.txtpb";
}

std::filesystem::path DefaultFinetuneConfig() {
  return std::filesystem::path(UNTHROTTLE_STUDY_CONFIG_DIR) / "drive_finetune.txtpb";
}

std::filesystem::path ShippedWarmFolder() { return UNTHROTTLE_SHIPPED_WARM_DIR; }

void AddDriveWarmOptions(CLI::App& command, DriveWarmOptions& options) {
  command.add_option("--out", options.out, "the warm stage's folder; run again to continue")
      ->capture_default_str();
  command.add_option("--config", options.config,
                     "run configuration (default: " + DefaultWarmConfig().string() + ")");
  command.add_option("--steps", options.steps, "environment steps (default: the config's)")
      ->check(CLI::PositiveNumber);
  command.add_option("--actors", options.actors, "free-running actors (default: the config's)")
      ->check(CLI::PositiveNumber);
  command.add_option("--set", options.overrides,
                     "override a run field, e.g. sac.backend=\"torch\"");
  command.add_flag("--verbose", options.verbose, "print the roles' logs (default: warnings only)");
}

void AddDriveStudyOptions(CLI::App& command, DriveStudyOptions& options) {
  command.add_option("--warm", options.warm,
                     "the folder of `unthrottle study drive-warm` (default: the shipped " +
                         ShippedWarmFolder().string() + ")");
  command.add_option("--out", options.out, "study folder (default: studies/drive-<date>)");
  command.add_option(
      "--config", options.config,
      "the arms' base configuration (default: " + DefaultFinetuneConfig().string() + ")");
  command.add_option("--settings", options.plan.settings, "settings d<density>-<auto|off|frozen>")
      ->delimiter(',')
      ->capture_default_str();
  command.add_option("--seeds", options.plan.seeds, "paired seeds")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  command.add_option("--first-seed", options.plan.first_seed, "first seed")->capture_default_str();
  command
      .add_option("--steps", options.plan.steps,
                  "environment steps per arm (default: the config's)")
      ->check(CLI::PositiveNumber);
  command
      .add_option("--eval-every", options.plan.eval_every,
                  "evaluation interval (default: the config's)")
      ->check(CLI::PositiveNumber);
  command.add_option("--eval-episodes", options.plan.eval_episodes, "evaluation episodes")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  command
      .add_option("--frozen-eval-episodes", options.plan.frozen_eval_episodes,
                  "evaluation episodes of the frozen settings")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  command
      .add_option("--last", options.plan.last_evaluations, "evaluations the report's means take")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  AddSweepOptions(command, options.jobs, options.plan.overrides, options.verbose);
}

int RunDriveWarmCommand(const DriveWarmOptions& options, const std::atomic<bool>& interrupt) {
  if (!options.verbose) spdlog::set_level(spdlog::level::warn);
  const std::filesystem::path warm_dir = options.out;
  const std::filesystem::path run_dir = warm_dir / kWarmRunFolder;
  if (!deploy::FinalEvaluation(run_dir)) {
    deploy::LaunchOptions launch;
    launch.run_dir = run_dir;
    launch.interrupt = &interrupt;
    launch.on_progress = ProgressPrinter();
    if (std::optional<config::RunConfig> resumable = Resumable(run_dir)) {
      if (!options.config.empty() || options.steps || options.actors || !options.overrides.empty())
        std::cout << "drive-warm: the run continues with its own config.txtpb; --config, --steps, "
                     "--actors and --set are not applied (remove the folder to start over)\n";
      launch.resume = true;
      std::cout << "drive-warm: continuing the run in " << run_dir.string() << " ("
                << deploy::DescribeResumeState(*resumable, run_dir) << ")" << std::endl;
      launch.resume_config = std::move(*resumable);
    } else {
      config::RunConfig config =
          LoadRunConfig(options.config.empty() ? DefaultWarmConfig().string() : options.config);
      if (options.steps > 0) config.set_total_steps(options.steps);
      if (options.actors > 0) config.mutable_actor()->set_num_actors(options.actors);
      ApplyOverrides(options.overrides, config);
      launch.config = config;
      std::cout << "drive-warm: " << config.total_steps() << " steps of vanilla SAC on drive at "
                << "traffic density " << config.env().drive().traffic_density() << " with "
                << config.actor().num_actors() << " actors, in " << run_dir.string() << std::endl;
    }
    const deploy::RunOutcome outcome = deploy::LaunchRun(launch);
    if (!outcome.completed) {
      std::cout << "drive-warm: " << (outcome.suspended ? "suspended" : "interrupted") << " after "
                << std::fixed << std::setprecision(0) << outcome.wall_s
                << " s; run the same command again to continue" << std::endl;
      return 130;
    }
  }
  SummarizeWarmRun(warm_dir);
  std::cout << study::DescribeWarm(study::ReadWarmSummary(warm_dir)) << "wrote "
            << (warm_dir / kWarmSummaryFile).string() << std::endl;
  return 0;
}

int RunDriveStudyCommand(DriveStudyOptions options, const std::atomic<bool>& interrupt) {
  if (!options.verbose) spdlog::set_level(spdlog::level::warn);
  if (options.jobs <= 0) options.jobs = MachineCores();
  const study::WarmCheckpoint warm = study::ReadWarmSummary(
      options.warm.empty() ? ShippedWarmFolder() : std::filesystem::path(options.warm));
  const std::filesystem::path study_dir =
      options.out.empty() ? DefaultStudyDir("drive") : options.out;
  const study::DrivePlan plan = study::PlanDriveStudy(
      LoadRunConfig(options.config.empty() ? DefaultFinetuneConfig().string() : options.config),
      warm, options.plan, study_dir);

  std::filesystem::create_directories(study_dir / "runs");
  study::SaveDriveStudySpec(study_dir / study::kDriveSpecFile, plan.spec);
  std::vector<deploy::SweepRun> runs;
  for (const study::DriveArmRun& arm : plan.runs)
    runs.push_back(deploy::SweepRun{arm.label, arm.config, arm.run_dir});
  std::cout << "study drive: " << runs.size() << " runs (" << options.plan.settings.size()
            << " settings x " << options.plan.seeds << " seeds x 2 arms, " << plan.spec.budget()
            << " steps, evaluation every " << plan.spec.eval_every() << " and at 0), "
            << options.jobs << " at a time, in " << study_dir.string() << "\n"
            << study::DescribeWarm(warm) << std::flush;

  StudyWallTime wall;
  const std::vector<deploy::SweepResult> results =
      RunStudySweep(runs, options.jobs, interrupt, study_dir, wall);

  const auto completed = [](const deploy::SweepResult& r) { return r.outcome.completed; };
  if (!std::all_of(results.begin(), results.end(), completed)) {
    std::cout << "study interrupted: " << std::count_if(results.begin(), results.end(), completed)
              << " of " << results.size()
              << " runs completed (their folders are kept); no report written\n";
    return 130;
  }
  std::vector<study::DrivePoint> points;
  std::vector<study::TrainingValue> training;
  for (size_t i = 0; i < results.size(); ++i) {
    const study::DriveArmRun& arm = plan.runs[i];
    const uint64_t seed = arm.seed;
    const std::filesystem::path& run_dir = results[i].outcome.run_dir;
    // From curve.csv, as the warm summary's held-out metrics, so that equal evaluations read
    // back equal (10 significant digits, deploy/curve_file.h).
    for (const msg::EvalResult& eval : deploy::ReadCurve(run_dir / "curve.csv").rows)
      points.push_back(study::DrivePointFromEval(arm.setting, arm.arm, seed, eval));
    const std::vector<study::TrainingValue> values =
        study::SummarizeTrainingStats(run_dir / "stats.jsonl", plan.spec.eval_every(),
                                      plan.spec.budget(), arm.setting, arm.arm, seed);
    training.insert(training.end(), values.begin(), values.end());
  }
  study::WriteDriveCurves(study_dir / study::kDriveCurvesFile, points);
  study::WriteTrainingValues(study_dir / study::kTrainingFile, training);
  const int status = study::RunReport(study_dir.string(), std::cout);
  const std::string timing = FormatSweepTiming(results, wall, options.jobs);
  std::cout << timing;
  study::WriteTextFile(study_dir / "timing.txt", timing);
  return status;
}

}  // namespace unthrottle::tools
