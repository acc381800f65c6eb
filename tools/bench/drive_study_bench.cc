// Throughput of the driving study's runs on this machine, on the real distributed system,
// and the study's projected wall time: a fine-tuning arm (lockstep, one update per
// environment step, density 0.3, bypass on), on the learner threads it gets in the study
// (--jobs runs at a time), and the warm checkpoint's training (free-running, density 0.1)
// with 1 and 2 actors, each on 1 and 2 learner threads (sac.num_threads) side by side, each
// from the study's checked-in configuration with a short budget. Rates are measured once
// learning runs (past learning_starts + 200 steps) until the last step, so start-up and the
// final evaluation are left out; the final evaluation's time is reported on its own. The
// steps are the learner's count (LearnerStepsPerS).
//
// The replay's capacity is cut to the run's budget: the rows stored and sampled are the same,
// and the table (about 2 KB per row at the driving observation) is not allocated and zeroed
// for a million rows before every short run.

#include <google/protobuf/util/json_util.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "common/run_config.h"
#include "deploy/launcher.h"
#include "proto/unthrottle/stats_keys.h"
#include "tools/cli/drive_study_command.h"
#include "tools/study/drive_plan.h"
#include "unthrottle/messages.pb.h"

namespace {

using namespace unthrottle;

// The measured warm runs' replay.learning_starts (the study's is 10,000): enough for both
// actors' blame windows, and a short run.
constexpr int64_t kWarmLearningStarts = 1000;

struct Measured {
  double steps_per_s = 0;
  double eval_s = 0;  // the final evaluation, as the evaluator timed it
  // Over the actors, the mean fraction of their time since they started spent waiting for weights
  // (the learner behind by actor.max_weight_lag updates) and for credit (replay.max_step_lead).
  double weights_wait_frac = 0, credit_wait_frac = 0;
  std::string learner_threads;  // as run_info.txt says it
};

// Environment steps per second over the learner's stats in <run_dir>/stats.jsonl (about one a
// second, on the learner's clock) whose env_steps (the steps collected when its latest batch
// was served, over all actors) are in [from, total): between the first and the last of them.
// Not the launcher's RunProgress.env_steps, which counts each actor's steps at the end of its
// latest episode, hundreds of steps behind in a driving run.
double LearnerStepsPerS(const std::filesystem::path& stats_jsonl, uint64_t from, uint64_t total) {
  std::ifstream in(stats_jsonl);
  if (!in) throw std::runtime_error(stats_jsonl.string() + ": cannot open the stats log");
  std::optional<std::pair<double, double>> first, last;  // (wall_time_s, env_steps)
  constexpr char kKey[] = "\"stats\":";
  std::string line;
  while (std::getline(in, line)) {
    const size_t at = line.find(kKey);
    if (at == std::string::npos || line.back() != '}') continue;
    const size_t begin = at + sizeof(kKey) - 1;
    msg::Stats stats;
    if (!google::protobuf::util::JsonStringToMessage(line.substr(begin, line.size() - 1 - begin),
                                                     &stats)
             .ok() ||
        stats.role() != "learner")
      continue;
    const auto steps = stats.values().find(stats::kEnvSteps);
    if (steps == stats.values().end() || steps->second < static_cast<double>(from) ||
        steps->second >= static_cast<double>(total))
      continue;
    if (!first) first.emplace(stats.wall_time_s(), steps->second);
    last.emplace(stats.wall_time_s(), steps->second);
  }
  if (!first || last->first <= first->first)
    throw std::runtime_error(stats_jsonl.string() + ": fewer than two learner stats between " +
                             std::to_string(from) + " and " + std::to_string(total) +
                             " steps; give the run more steps");
  return (last->second - first->second) / (last->first - first->first);
}

Measured Measure(config::RunConfig config, int parallel_runs) {
  config.mutable_eval()->set_eval_every(config.total_steps() * 10);
  config.mutable_eval()->set_eval_at_start(false);
  config.mutable_replay()->set_capacity(config.total_steps());
  deploy::LaunchOptions options;
  options.config = config;
  options.parallel_runs = parallel_runs;
  options.run_dir = std::filesystem::temp_directory_path() /
                    ("unthrottle-bench-drive-study-" + std::to_string(getpid()));
  Measured measured;
  measured.learner_threads = ResolveLearnerThreads(config, parallel_runs);
  // The run folder goes however the measurement ends.
  struct Removed {
    std::filesystem::path dir;
    ~Removed() { std::filesystem::remove_all(dir); }
  } removed{options.run_dir};
  const uint64_t from = config.replay().learning_starts() + 200;
  const deploy::RunOutcome outcome = deploy::LaunchRun(options);
  if (!outcome.completed) throw std::runtime_error("the benchmark run did not complete");
  measured.steps_per_s =
      LearnerStepsPerS(options.run_dir / "stats.jsonl", from, config.total_steps());
  const auto& evaluator = outcome.final_stats.at("evaluator").values();
  if (evaluator.count("last_eval_s")) measured.eval_s = evaluator.at("last_eval_s");
  int actors = 0;
  for (const auto& [role, stats] : outcome.final_stats) {
    if (role.rfind("actor/", 0) != 0 || stats.wall_time_s() <= 0) continue;
    const auto& values = stats.values();
    const auto value = [&values](const char* key) {
      return values.count(key) ? values.at(key) : 0.0;
    };
    measured.weights_wait_frac += value("weights_wait_s") / stats.wall_time_s();
    measured.credit_wait_frac += value("credit_wait_s") / stats.wall_time_s();
    ++actors;
  }
  if (actors > 0) {
    measured.weights_wait_frac /= actors;
    measured.credit_wait_frac /= actors;
  }
  return measured;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"throughput of the driving study's runs and the study's projected wall time"};
  int64_t arm_steps = 3000, warm_steps = 4000;
  int64_t budget = 100000, warm_budget = 1000000, eval_every = 5000;
  int seeds = 3, jobs = 2, repeats = 1;
  app.add_option("--arm-steps", arm_steps, "steps of the measured fine-tuning arm")
      ->capture_default_str();
  app.add_option("--warm-steps", warm_steps, "steps of each measured warm run")
      ->capture_default_str();
  app.add_option("--repeats", repeats, "runs of each warm case (actors, threads), interleaved")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--budget", budget, "projection: steps per fine-tuning arm")
      ->capture_default_str();
  app.add_option("--warm-budget", warm_budget, "projection: steps of the warm run")
      ->capture_default_str();
  app.add_option("--eval-every", eval_every, "projection: evaluation interval")
      ->capture_default_str();
  app.add_option("--seeds", seeds, "projection: paired seeds")->capture_default_str();
  app.add_option("--jobs", jobs,
                 "fine-tuning runs in parallel: the measured arm's learner threads (its share "
                 "of the cores) and the projection")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  CLI11_PARSE(app, argc, argv);
  spdlog::set_level(spdlog::level::warn);
  try {
    config::RunConfig arm = study::DriveArmConfig(
        LoadRunConfig(tools::DefaultFinetuneConfig().string()),
        study::ParseDriveSetting("d0.3-auto", 20, 50), "bypass", /*seed=*/1, "", {});
    // A fresh network: an update and an environment step cost the same whatever the weights.
    arm.mutable_sac()->clear_warm_start();
    arm.set_total_steps(arm_steps);
    const Measured lockstep = Measure(arm, /*parallel_runs=*/jobs);
    std::cout << std::fixed << std::setprecision(0)
              << "fine-tuning arm, lockstep, density 0.3, learner threads "
              << lockstep.learner_threads << ": " << lockstep.steps_per_s
              << " steps/s; one evaluation of 20 episodes " << std::setprecision(2)
              << lockstep.eval_s << " s (untrained policy)" << std::endl;

    // The warm stage is a lone run (`unthrottle study drive-warm`): its learner threads are
    // what sac.num_threads resolves to for one run at a time.
    const config::RunConfig shipped_warm = LoadRunConfig(tools::DefaultWarmConfig().string());
    config::RunConfig resolved = shipped_warm;
    const std::string default_threads = ResolveLearnerThreads(resolved, /*parallel_runs=*/1);
    const int warm_threads = resolved.sac().num_threads();
    std::cout << "warm training, free-running, density 0.1 (replay.max_step_lead "
              << shipped_warm.replay().max_step_lead() << ", actor.max_weight_lag "
              << shipped_warm.actor().max_weight_lag() << "), steps/s over steps "
              << kWarmLearningStarts + 200 << "-" << warm_steps
              << " of each run; the warm stage's learner "
              << "threads by default: " << default_threads << "\n"
              << "  actors  threads  steps/s  weights-wait  credit-wait" << std::endl;
    // Each repeat runs the four cases in the order 1/1, 1/2, 2/2, 2/1 (actors/threads), every
    // other repeat in reverse, so that a neighbour's load that drifts over the minutes weighs
    // on both thread counts alike; rate[{actors, threads}] holds every repeat's steps/s.
    const std::vector<std::pair<int, int>> cases = {{1, 1}, {1, 2}, {2, 2}, {2, 1}};
    std::map<std::pair<int, int>, std::vector<double>> rate;
    for (int repeat = 0; repeat < repeats; ++repeat) {
      for (size_t i = 0; i < cases.size(); ++i) {
        const auto [actors, threads] = cases[repeat % 2 == 0 ? i : cases.size() - 1 - i];
        config::RunConfig warm = shipped_warm;
        warm.set_total_steps(warm_steps);
        warm.mutable_replay()->set_learning_starts(kWarmLearningStarts);
        warm.mutable_actor()->set_num_actors(actors);
        warm.mutable_sac()->set_num_threads(threads);
        const Measured measured = Measure(warm, /*parallel_runs=*/1);
        rate[{actors, threads}].push_back(measured.steps_per_s);
        std::cout << std::setprecision(0) << "  " << std::setw(6) << actors << "  " << std::setw(7)
                  << threads << "  " << std::setw(7) << measured.steps_per_s << "  "
                  << std::setprecision(2) << std::setw(12) << measured.weights_wait_frac << "  "
                  << std::setw(11) << measured.credit_wait_frac << std::endl;
      }
    }
    const auto median = [&rate](int actors, int threads) {
      std::vector<double> values = rate.at({actors, threads});
      std::sort(values.begin(), values.end());
      const size_t n = values.size();
      return n % 2 == 1 ? values[n / 2] : (values[n / 2 - 1] + values[n / 2]) / 2;
    };
    for (int actors : {1, 2})
      std::cout << std::setprecision(0) << "  " << actors << " actor" << (actors > 1 ? "s" : " ")
                << ", steps/s (median of " << repeats << "): 1 learner thread " << median(actors, 1)
                << ", 2 threads " << median(actors, 2) << ": " << std::setprecision(2)
                << median(actors, 2) / median(actors, 1) << "x" << std::endl;
    std::cout << "  (weights-wait, credit-wait: the actors' mean fraction of their time spent "
                 "waiting for a new policy, the learner being max_weight_lag updates behind, or "
                 "for credit)"
              << std::endl;

    // The study: the warm run at its default thread count, then 4 settings x 2 arms x seeds
    // fine-tuning runs, `jobs` at a time; each evaluates at 0, every eval_every and at the end
    // (20 episodes, 50 for the two frozen settings).
    const auto at_default = [&](int actors) {
      return median(actors, rate.count({actors, warm_threads}) > 0 ? warm_threads : 2);
    };
    const double warm_s = static_cast<double>(warm_budget) / std::max(at_default(1), at_default(2));
    const double evaluations = static_cast<double>(budget / eval_every) + 2;
    const double arm_training_s = static_cast<double>(budget) / lockstep.steps_per_s;
    const double per_seed_s = 2 * (2 * (arm_training_s + evaluations * lockstep.eval_s) +
                                   2 * (arm_training_s + evaluations * lockstep.eval_s * 2.5));
    const double finetune_s = per_seed_s * seeds / jobs;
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
