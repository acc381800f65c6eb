// End-to-end throughput of a toy run on the real distributed system: lockstep (one update per
// step, the published protocol) and free-running with 1 and 2 actors, each beside the bare
// cost of the learner's update measured in the same process, so the overhead of the
// distributed path is visible.

#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdlib>
#include <unistd.h>
#include <iomanip>
#include <iostream>
#include <thread>
#include <vector>

#include "common/run_config.h"
#include "common/seeding.h"
#include "deploy/launcher.h"
#include "learner/backend.h"
#include "learner/blas_info.h"
#include "proto/wire/pubsub.h"
#include "proto/wire/topics.h"

namespace {

using namespace unthrottle;
using Clock = std::chrono::steady_clock;

// Updates per second of the bare backend on random toy batches.
double BareUpdatesPerSecond(const config::SacConfig& sac, int updates) {
  const int obs_dim = 2, act_dim = 1, batch = sac.batch_size();
  auto backend = learner::MakeLearnerBackend(obs_dim, act_dim, sac, /*run_seed=*/1);
  Rng rng(7);
  auto fill = [&](std::vector<float>& v, size_t n, double low, double high) {
    v.resize(n);
    for (float& x : v) x = static_cast<float>(rng.Uniform(low, high));
  };
  std::vector<float> obs, action, reward, next_obs, terminated(batch, 0.f), blame(batch, 1.f);
  fill(obs, batch * obs_dim, -1, 1);
  fill(action, batch * act_dim, -1, 1);
  fill(reward, batch, -2, 0);
  fill(next_obs, batch * obs_dim, -1, 1);
  learner::BatchView view{batch, obs.data(), action.data(), reward.data(), next_obs.data(),
                          terminated.data(), blame.data()};
  for (int i = 0; i < 20; ++i) backend->Update(view);
  const auto started = Clock::now();
  for (int i = 0; i < updates; ++i) backend->Update(view);
  return updates / std::chrono::duration<double>(Clock::now() - started).count();
}

struct Scenario {
  std::string name;
  int actors;
  int64_t lead;
  int64_t lag;
};

struct Measured {
  double steps_per_s = 0;
  double learner_busy = 0;  // share of the learner's time spent not waiting for batches
  double ratio = 0;         // updates per step, measured by the replay
};

Measured RunScenario(const Scenario& scenario, const std::string& backend, int64_t steps) {
  config::RunConfig config;
  config.set_run_id("bench-e2e-" + scenario.name + "-" + std::to_string(getpid()));
  config.set_seed(1);
  config.set_total_steps(steps);
  config.set_output_dir("/tmp/unthrottle-bench-e2e");
  config.mutable_env()->set_name("double_integrator");
  config.mutable_replay()->set_learning_starts(1000);
  config.mutable_replay()->set_capacity(100000);
  config.mutable_replay()->set_max_step_lead(scenario.lead);
  config.mutable_actor()->set_num_actors(scenario.actors);
  config.mutable_actor()->set_max_weight_lag(scenario.lag);
  config.mutable_actor()->set_flush_transitions(scenario.lead > 1 ? 16 : 1);
  config.mutable_eval()->set_eval_every(steps);
  config.mutable_sac()->set_backend(backend);

  // Watch the run's stats from a participant of its own (same run id: same tag and partition).
  wire::ParticipantOptions watch_options;
  watch_options.run_id = config.run_id();
  watch_options.sender = "bench";
  wire::Participant watcher(watch_options);
  wire::Subscriber<msg::Stats> stats(watcher, wire::kStatsTopic);

  deploy::LaunchOptions options;
  options.config = config;
  const auto outcome = deploy::LaunchRun(options);

  Measured measured;
  measured.steps_per_s = steps / outcome.wall_s;
  double wait_sum = 0;
  int wait_count = 0;
  while (auto received = stats.Poll()) {
    const auto& values = received->message.values();
    if (received->message.role() == "learner" && values.count("wait_frac") &&
        values.at("updates_per_s") > 0) {
      wait_sum += values.at("wait_frac");
      ++wait_count;
    }
    if (received->message.role() == "replay" && values.count("measured_ratio"))
      measured.ratio = values.at("measured_ratio");
  }
  measured.learner_busy = wait_count ? 1.0 - wait_sum / wait_count : 0;
  return measured;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"end-to-end environment steps per second of a toy run"};
  int64_t steps = 6000;
  std::string backend = "torch";
  app.add_option("--steps", steps, "environment steps per scenario")->capture_default_str();
  app.add_option("--backend", backend, "learner backend: torch | eigen")->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  std::cout << learner::FormatBlasInfo(learner::DescribeBlas()) << "\n";
  config::SacConfig sac;
  sac.set_backend(backend);
  const double bare = BareUpdatesPerSecond(sac, 2000);
  std::cout << "bare " << backend << " update, toy size ([64, 64], batch 256): " << std::fixed
            << std::setprecision(0) << bare << " updates/s\n\n";

  const std::vector<Scenario> scenarios = {
      {"lockstep", 1, 1, 0}, {"free-1-actor", 1, 256, 8}, {"free-2-actors", 2, 256, 8}};
  std::cout << std::left << std::setw(16) << "scenario" << std::right << std::setw(12) << "steps/s"
            << std::setw(16) << "vs bare update" << std::setw(15) << "learner busy" << std::setw(14)
            << "ratio" << "\n";
  for (const auto& scenario : scenarios) {
    const Measured m = RunScenario(scenario, backend, steps);
    // Before learning starts there is no update; the share is over the whole run.
    std::cout << std::left << std::setw(16) << scenario.name << std::right << std::setw(12)
              << std::setprecision(0) << m.steps_per_s << std::setw(15) << std::setprecision(2)
              << m.steps_per_s / bare << "x" << std::setw(14) << std::setprecision(0)
              << 100 * m.learner_busy << "%" << std::setw(14) << std::setprecision(3) << m.ratio
              << "\n";
  }
  std::cout << "\n(" << steps << " steps per scenario, learning_starts 1000, one update per step; "
            << "'vs bare update' = end-to-end steps/s over the bare updates/s)\n";
  return 0;
}
