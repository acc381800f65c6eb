// End-to-end throughput of a toy run on the real distributed system: per arm (the toy study's
// baseline, gated and ungated), the bare cost of the learner's update, serial mode (the same
// lockstep run as one loop on one thread, deploy/serial_host.h) and lockstep in embedded mode
// (its pipeline on the transport --transport names, dds.embedded_transport), all measured in
// the same process, so that lockstep minus serial is the cost of the distributed pipeline per
// step; then free-running with 1 and 2 actors (baseline arm).

#include <sys/resource.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdlib>
#include <iomanip>
#include <iostream>
#include <map>
#include <optional>
#include <thread>
#include <vector>

#include "common/run_config.h"
#include "common/seeding.h"
#include "deploy/launcher.h"
#include "learner/backend.h"
#include "learner/blas_info.h"
#include "proto/unthrottle/stats_keys.h"
#include "proto/wire/hop_times.h"
#include "proto/wire/pubsub.h"
#include "proto/wire/topics.h"
#include "tools/study/arms.h"

namespace {

constexpr int64_t kLearningStarts = 1000;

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
  learner::BatchView view{batch,           obs.data(),        action.data(), reward.data(),
                          next_obs.data(), terminated.data(), blame.data()};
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
  std::string mode = "embedded";
};

// What this process used, every thread (and every role of an embedded run) in: user and
// system time, and the times a thread went to sleep waiting (voluntary context switches: each
// is a wake-up later, the pipeline's hand-offs among them). Unlike wall time, neither grows
// much when other jobs load the machine.
struct ProcessUsage {
  double cpu_s = 0;
  uint64_t waits = 0;
};
ProcessUsage ProcessUse() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  const auto seconds = [](const timeval& time) { return time.tv_sec + 1e-6 * time.tv_usec; };
  return {seconds(usage.ru_utime) + seconds(usage.ru_stime), static_cast<uint64_t>(usage.ru_nvcsw)};
}

struct Measured {
  double wall_s = 0;  // the whole run: start-up, warm-up, updates, final evaluation, exit
  double steps_per_s = 0;
  double cpu_us_per_step = 0;  // CPU time of the whole run (all its threads) per step
  double waits_per_step = 0;   // voluntary context switches of all its threads per step
  double learner_busy = 0;     // share of the learner's time spent not waiting for batches
  double ratio = 0;            // updates per step, measured by the replay
  std::map<std::string, wire::HopTimes> hops;  // per topic, over the run (not serial mode)
};

Measured RunScenario(const Scenario& scenario, const config::SacConfig& sac, int64_t steps,
                     const std::string& transport) {
  config::RunConfig config;
  config.set_run_id("bench-e2e-" + scenario.name + "-" + std::to_string(getpid()));
  config.set_seed(1);
  config.set_total_steps(steps);
  config.set_output_dir("/tmp/unthrottle-bench-e2e");
  config.mutable_env()->set_name("double_integrator");
  config.mutable_replay()->set_learning_starts(kLearningStarts);
  config.mutable_replay()->set_capacity(100000);
  config.mutable_replay()->set_max_step_lead(scenario.lead);
  config.mutable_actor()->set_num_actors(scenario.actors);
  config.mutable_actor()->set_max_weight_lag(scenario.lag);
  config.mutable_actor()->set_flush_transitions(scenario.lead > 1 ? 16 : 1);
  config.mutable_eval()->set_eval_every(steps);
  config.set_mode(scenario.mode);
  config.mutable_dds()->set_embedded_transport(transport);
  *config.mutable_sac() = sac;

  // Watch the run's stats from a participant of its own (same run id: same tag and partition).
  // Serial mode has nothing on DDS to watch, and the bench adds no participant to it.
  std::optional<wire::Participant> watcher;
  std::optional<wire::Subscriber<msg::Stats>> published;
  if (scenario.mode != "serial") {
    wire::ParticipantOptions watch_options;
    watch_options.run_id = config.run_id();
    watch_options.sender = "bench";
    watcher.emplace(watch_options);
    published.emplace(*watcher, wire::kStatsTopic);
  }

  deploy::LaunchOptions options;
  options.config = config;
  wire::ResetHopTimes();
  const ProcessUsage before = ProcessUse();
  const auto outcome = deploy::LaunchRun(options);

  Measured measured;
  measured.hops = wire::ReadHopTimes();
  measured.wall_s = outcome.wall_s;
  measured.steps_per_s = steps / outcome.wall_s;
  const ProcessUsage after = ProcessUse();
  measured.cpu_us_per_step = 1e6 * (after.cpu_s - before.cpu_s) / steps;
  measured.waits_per_step = static_cast<double>(after.waits - before.waits) / steps;
  double wait_sum = 0;
  int wait_count = 0;
  while (published) {
    auto received = published->Poll();
    if (!received) break;
    const auto& values = received->message.values();
    if (received->message.role() == "learner" && values.count(stats::kWaitFrac) &&
        values.at(stats::kUpdatesPerS) > 0) {
      wait_sum += values.at(stats::kWaitFrac);
      ++wait_count;
    }
  }
  // A serial run never waits: its one loop updates as soon as a step allows it.
  measured.learner_busy = scenario.mode == "serial" ? 1.0
                          : wait_count              ? 1.0 - wait_sum / wait_count
                                                    : 0;
  // Every role's last stats, as the launcher (or the serial loop) kept them.
  const auto replay = outcome.final_stats.find("replay");
  if (replay != outcome.final_stats.end() && replay->second.values().count(stats::kMeasuredRatio))
    measured.ratio = replay->second.values().at(stats::kMeasuredRatio);
  return measured;
}

// Per topic on a lockstep step's path, what each message costs (microseconds): serialising,
// the write call, from the write to the reader's take (wake-up and waiting included), parsing;
// and per step, how many there were and their total.
void PrintHops(const std::map<std::string, wire::HopTimes>& hops, const std::string& arm,
               int64_t steps, const std::string& transport) {
  std::cout << "\nlockstep per hop (" << arm << " arm, " << transport
            << " transport; us per message, from wire/hop_times.h)\n"
            << std::left << std::setw(17) << "topic" << std::right << std::setw(11) << "msgs/step"
            << std::setw(9) << "encode" << std::setw(8) << "write" << std::setw(14) << "write->take"
            << std::setw(9) << "decode" << std::setw(16) << "us/step (all)"
            << "\n";
  double total_us = 0;
  for (const wire::TopicSpec& topic :
       {wire::kTransitionsTopic, wire::kCreditTopic, wire::kSampleRequestsTopic,
        wire::kSampleBatchesTopic, wire::kWeightsTopic}) {
    const auto found = hops.find(topic.name);
    if (found == hops.end() || found->second.written == 0) continue;
    const wire::HopTimes& hop = found->second;
    const auto per = [](uint64_t ns, uint64_t count) { return count ? 1e-3 * ns / count : 0.0; };
    const double step_us =
        1e-3 * (hop.encode_ns + hop.write_ns + hop.transit_ns + hop.decode_ns) / steps;
    total_us += step_us;
    std::cout << std::left << std::setw(17) << topic.name << std::right << std::setprecision(2)
              << std::setw(11) << static_cast<double>(hop.written) / steps << std::setprecision(1)
              << std::setw(9) << per(hop.encode_ns, hop.written) << std::setw(8)
              << per(hop.write_ns, hop.written) << std::setw(14) << per(hop.transit_ns, hop.taken)
              << std::setw(9) << per(hop.decode_ns, hop.taken) << std::setw(16) << step_us << "\n";
  }
  std::cout << "(write->take starts inside the write call; a lockstep step waits on these in "
               "turn, so their sum, "
            << std::setprecision(0) << total_us
            << " us/step, bounds the pipeline's share of it from above)\n";
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"end-to-end environment steps per second of a toy run"};
  int64_t steps = 6000;
  std::string backend = "torch";
  std::string transport = config::DdsConfig().embedded_transport();
  app.add_option("--steps", steps, "environment steps per scenario")->capture_default_str();
  app.add_option("--backend", backend, "learner backend: torch | eigen")->capture_default_str();
  app.add_option("--transport", transport, "embedded mode's pipeline: in_process | dds")
      ->check(CLI::IsMember({"in_process", "dds"}))
      ->capture_default_str();
  // Fewer runs for repeated A/B measurements and profiles of the lockstep pipeline.
  std::vector<std::string> arms = {"baseline", "gated", "ungated"};
  bool serial_runs = true;
  bool free_running = true;
  app.add_option("--arms", arms, "the arms to run lockstep (baseline gated ungated)")
      ->check(CLI::IsMember({"baseline", "gated", "ungated"}))
      ->capture_default_str();
  app.add_option("--serial", serial_runs, "run each arm in serial mode too")->capture_default_str();
  app.add_option("--free-running", free_running, "run the free-running scenarios")
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  if (steps < kLearningStarts + 1000) {
    std::cerr << "bench e2e: --steps must be at least " << kLearningStarts + 1000
              << " (learning starts at " << kLearningStarts << ")\n";
    return 2;
  }
  // The shorter run of the steady rate: a fifth of the updates.
  const int64_t short_steps = kLearningStarts + (steps - kLearningStarts) / 5;

  std::cout << learner::FormatBlasInfo(learner::DescribeBlas()) << "\n\n";
  std::cout << std::fixed;

  // Per arm: the bare update, the same lockstep run serial and embedded.
  std::cout << "lockstep per arm (toy size: [64, 64], batch 256, " << backend << " backend, "
            << transport << " transport)\n"
            << std::left << std::setw(10) << "arm" << std::right << std::setw(16)
            << "bare updates/s" << std::setw(16) << "serial steps/s" << std::setw(18)
            << "lockstep steps/s" << std::setw(16) << "serial vs bare" << std::setw(18)
            << "pipe wall us/step" << std::setw(20) << "serial cpu us/step" << std::setw(17)
            << "pipe cpu us/step" << std::setw(12) << "waits/step" << std::setw(16)
            << "steady steps/s" << std::setw(16) << "steady vs bare"
            << "\n";
  const Scenario serial{"serial", 1, 1, 0, "serial"};
  const Scenario lockstep{"lockstep", 1, 1, 0};
  std::map<std::string, wire::HopTimes> baseline_hops;
  std::string hops_arm;
  for (const std::string& arm : arms) {
    config::SacConfig sac;
    sac.set_backend(backend);
    study::ApplyArm(arm, sac);
    const double bare = BareUpdatesPerSecond(sac, 2000);
    // Without the serial run its columns compare with the bare update instead.
    Measured bare_only;
    bare_only.steps_per_s = bare;
    const Measured one_loop = serial_runs ? RunScenario(serial, sac, steps, transport) : bare_only;
    const Measured embedded = RunScenario(lockstep, sac, steps, transport);
    // The steady lockstep rate, one update per step: the run's wall time less that of a
    // shorter run of the same configuration, which has the same start-up, warm-up (steps
    // without updates, which the whole run's steps/s counts too) and final evaluation.
    const Measured shorter = RunScenario(lockstep, sac, short_steps, transport);
    const double steady = (steps - short_steps) / std::max(1e-9, embedded.wall_s - shorter.wall_s);
    if (hops_arm.empty()) {
      hops_arm = arm;
      baseline_hops = embedded.hops;
    }
    // What the distributed run costs per step beyond the serial one: the pipeline, in wall
    // time and in CPU time (which a busy machine disturbs less).
    const double pipeline_us = 1e6 / embedded.steps_per_s - 1e6 / one_loop.steps_per_s;
    std::cout << std::left << std::setw(10) << arm << std::right << std::setw(16)
              << std::setprecision(0) << bare << std::setw(16) << one_loop.steps_per_s
              << std::setw(18) << embedded.steps_per_s << std::setw(15) << std::setprecision(2)
              << one_loop.steps_per_s / bare << "x" << std::setw(18) << std::setprecision(0)
              << pipeline_us << std::setw(20) << one_loop.cpu_us_per_step << std::setw(17)
              << embedded.cpu_us_per_step - one_loop.cpu_us_per_step << std::setw(12)
              << std::setprecision(2) << embedded.waits_per_step << std::setw(16)
              << std::setprecision(0) << steady << std::setw(15) << std::setprecision(2)
              << steady / bare << "x\n";
  }

  if (!serial_runs)
    std::cout << "(--serial false: the serial columns are the bare update's, the cpu ones the "
                 "lockstep run's whole CPU time per step)\n";
  PrintHops(baseline_hops, hops_arm, steps, transport);
  if (!free_running) return 0;

  config::SacConfig sac;
  sac.set_backend(backend);
  const double bare = BareUpdatesPerSecond(sac, 2000);
  std::cout << "\nfree-running (baseline arm; bare update " << std::setprecision(0) << bare
            << " updates/s)\n";
  const std::vector<Scenario> scenarios = {{"free-1-actor", 1, 256, 8},
                                           {"free-2-actors", 2, 256, 8}};
  std::cout << std::left << std::setw(16) << "scenario" << std::right << std::setw(12) << "steps/s"
            << std::setw(16) << "vs bare update" << std::setw(15) << "learner busy" << std::setw(14)
            << "ratio"
            << "\n";
  for (const auto& scenario : scenarios) {
    const Measured m = RunScenario(scenario, sac, steps, transport);
    // Before learning starts there is no update; the share is over the whole run.
    std::cout << std::left << std::setw(16) << scenario.name << std::right << std::setw(12)
              << std::setprecision(0) << m.steps_per_s << std::setw(15) << std::setprecision(2)
              << m.steps_per_s / bare << "x" << std::setw(14) << std::setprecision(0)
              << 100 * m.learner_busy << "%" << std::setw(14) << std::setprecision(3) << m.ratio
              << "\n";
  }
  std::cout << "\n(" << steps << " steps per run, learning_starts " << kLearningStarts
            << ", one update per step in "
            << "lockstep; 'serial vs bare' = serial steps/s over the bare updates/s; 'pipe wall' "
            << "= 1/lockstep - 1/serial per step and 'pipe cpu' the same in CPU time of all "
            << "threads: what the distributed pipeline adds; 'waits/step' = the lockstep "
            << "run's voluntary context switches per step, all threads; 'steady' = lockstep "
            << "steps/s once learning runs: (steps - " << short_steps << ") over the wall time "
            << "less that of a " << short_steps << "-step run, so start-up, warm-up and the final "
            << "evaluation cancel)\n";
  return 0;
}
