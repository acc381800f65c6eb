// Throughput of the driving study's runs on this machine, on the real distributed system,
// and the study's projected wall time: a fine-tuning arm (lockstep, one update per
// environment step, density 0.3, bypass on) and the warm checkpoint's training
// (free-running, 1 and 2 actors, density 0.1), each from the study's checked-in
// configuration with a short budget. Rates are measured once learning runs (past
// learning_starts + 200 steps) until the last step, so start-up and the final evaluation
// are left out; the final evaluation's time is reported on its own.

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <iomanip>
#include <iostream>
#include <optional>

#include "common/run_config.h"
#include "deploy/launcher.h"
#include "tools/cli/drive_study_command.h"
#include "tools/study/drive_plan.h"

namespace {

using namespace unthrottle;

struct Measured {
  double steps_per_s = 0;
  double eval_s = 0;  // the final evaluation, as the evaluator timed it
};

Measured Measure(config::RunConfig config) {
  config.mutable_eval()->set_eval_every(config.total_steps() * 10);
  config.mutable_eval()->set_eval_at_start(false);
  const uint64_t from = config.replay().learning_starts() + 200;
  std::optional<deploy::RunProgress> first, last;
  deploy::LaunchOptions options;
  options.config = config;
  options.run_dir = std::filesystem::temp_directory_path() /
                    ("unthrottle-bench-drive-study-" + std::to_string(getpid()));
  options.on_progress = [&](const deploy::RunProgress& progress) {
    if (progress.env_steps < from || progress.env_steps >= progress.total_steps) return;
    if (!first) first = progress;
    last = progress;
  };
  const deploy::RunOutcome outcome = deploy::LaunchRun(options);
  std::filesystem::remove_all(options.run_dir);
  if (!outcome.completed) throw std::runtime_error("the benchmark run did not complete");
  Measured measured;
  if (first && last && last->elapsed_s > first->elapsed_s)
    measured.steps_per_s = static_cast<double>(last->env_steps - first->env_steps) /
                           (last->elapsed_s - first->elapsed_s);
  const auto& evaluator = outcome.final_stats.at("evaluator").values();
  if (evaluator.count("last_eval_s")) measured.eval_s = evaluator.at("last_eval_s");
  return measured;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"throughput of the driving study's runs and the study's projected wall time"};
  int64_t arm_steps = 3000, warm_steps = 4000;
  int64_t budget = 100000, warm_budget = 1000000, eval_every = 5000;
  int seeds = 3, jobs = 2;
  app.add_option("--arm-steps", arm_steps, "steps of the measured fine-tuning arm")
      ->capture_default_str();
  app.add_option("--warm-steps", warm_steps, "steps of each measured warm run")
      ->capture_default_str();
  app.add_option("--budget", budget, "projection: steps per fine-tuning arm")
      ->capture_default_str();
  app.add_option("--warm-budget", warm_budget, "projection: steps of the warm run")
      ->capture_default_str();
  app.add_option("--eval-every", eval_every, "projection: evaluation interval")
      ->capture_default_str();
  app.add_option("--seeds", seeds, "projection: paired seeds")->capture_default_str();
  app.add_option("--jobs", jobs, "projection: fine-tuning runs in parallel")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  spdlog::set_level(spdlog::level::warn);
  try {
    config::RunConfig arm = study::DriveArmConfig(
        LoadRunConfig(tools::DefaultFinetuneConfig().string()),
        study::ParseDriveSetting("d0.3-auto", 20, 50), "bypass", /*seed=*/1, "", {});
    // A fresh network: an update and an environment step cost the same whatever the weights.
    arm.mutable_sac()->clear_warm_start();
    arm.set_total_steps(arm_steps);
    const Measured lockstep = Measure(arm);
    std::cout << std::fixed << std::setprecision(0)
              << "fine-tuning arm, lockstep, density 0.3: " << lockstep.steps_per_s
              << " steps/s; one evaluation of 20 episodes " << std::setprecision(2)
              << lockstep.eval_s << " s (untrained policy)" << std::endl;

    config::RunConfig warm = LoadRunConfig(tools::DefaultWarmConfig().string());
    warm.set_total_steps(warm_steps);
    warm.mutable_replay()->set_learning_starts(1000);
    double warm_rate[3] = {0, 0, 0};
    for (int actors : {1, 2}) {
      warm.mutable_actor()->set_num_actors(actors);
      warm_rate[actors] = Measure(warm).steps_per_s;
      std::cout << std::setprecision(0) << "warm training, free-running, " << actors << " actor"
                << (actors > 1 ? "s" : "") << ", density 0.1: " << warm_rate[actors] << " steps/s"
                << std::endl;
    }

    // The study: the warm run, then 4 settings x 2 arms x seeds fine-tuning runs, `jobs` at
    // a time; each evaluates at 0, every eval_every and at the end (20 episodes, 50 for the
    // two frozen settings).
    const double warm_s = static_cast<double>(warm_budget) / std::max(warm_rate[1], warm_rate[2]);
    const double evaluations = static_cast<double>(budget / eval_every) + 2;
    const double arm_training_s = static_cast<double>(budget) / lockstep.steps_per_s;
    const double per_seed_s = 2 * (2 * (arm_training_s + evaluations * lockstep.eval_s) +
                                   2 * (arm_training_s + evaluations * lockstep.eval_s * 2.5));
    const double finetune_s = per_seed_s * seeds / std::max(1, jobs);
    std::cout << std::setprecision(1) << "projected study on this machine: warm run " << warm_budget
              << " steps " << warm_s / 3600 << " h; fine-tuning " << 8 * seeds << " runs of "
              << budget << " steps, " << jobs << " at a time, " << finetune_s / 3600 << " h; total "
              << (warm_s + finetune_s) / 3600 << " h\n"
              << "(evaluations timed with an untrained policy, whose episodes end early: a "
                 "driving policy's run up to the 1000-step horizon and cost more)"
              << std::endl;
  } catch (const std::exception& error) {
    std::cerr << "bench drive-study: " << error.what() << "\n";
    return 1;
  }
  return 0;
}
