// unthrottle-bench-drive-env: environment steps per second of "drive" on one core, with and
// without the lidar, and the per-step cost split (physics, traffic, lidar). The ego is driven
// by the scripted route follower (its cost is outside the timed Step calls); resets are timed
// with the map cache warm, as in training on a fixed scenario set.
//
//   unthrottle-bench-drive-env --steps 200000 --density 0.1 --scenarios 50

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <vector>

#include "actors/envs/drive/drive_env.h"
#include "actors/envs/drive/route_follower.h"

namespace {

using Clock = std::chrono::steady_clock;
using unthrottle::actors::DriveEnv;

struct Result {
  double steps_per_second = 0;
  double seconds = 0;
  long steps = 0;
  long episodes = 0;
};

Result Run(DriveEnv& env, long steps, int scenarios, bool profile) {
  const unthrottle::drive::RouteFollower follower(/*target_km_h=*/60);
  std::vector<float> obs(env.spec().obs_dim);
  env.set_profiling(profile);
  env.ResetTimings();
  Result result;
  double timed = 0;
  uint64_t scenario = 0;
  auto t = Clock::now();
  env.ResetScenario(scenario, obs.data());
  timed += std::chrono::duration<double>(Clock::now() - t).count();
  for (long i = 0; i < steps; ++i) {
    float action[2];
    follower.Act(env, action);
    t = Clock::now();
    const auto r = env.Step(action, obs.data());
    if (r.terminated || r.truncated) {
      scenario = (scenario + 1) % scenarios;
      env.ResetScenario(scenario, obs.data());
      ++result.episodes;
    }
    timed += std::chrono::duration<double>(Clock::now() - t).count();
  }
  result.steps = steps;
  result.seconds = timed;
  result.steps_per_second = steps / timed;
  return result;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Steps per second of the drive environment on one core"};
  long steps = 200000;
  double density = 0.1;
  int scenarios = 50;
  std::string map = "3";
  app.add_option("--steps", steps, "timed environment steps per configuration")
      ->check(CLI::PositiveNumber);
  app.add_option("--density", density, "traffic_density");
  app.add_option("--scenarios", scenarios, "scenarios cycled through (seeds 0..n-1)")
      ->check(CLI::PositiveNumber);
  app.add_option("--map", map, "env.drive.map");
  CLI11_PARSE(app, argc, argv);

  std::printf("drive env, map %s, traffic_density %.2f, %d scenarios, %ld steps each\n",
              map.c_str(), density, scenarios, steps);
  for (bool lidar : {true, false}) {
    unthrottle::config::EnvConfig config;
    config.set_name("drive");
    config.mutable_drive()->set_map(map);
    config.mutable_drive()->set_traffic_density(density);
    config.mutable_drive()->set_use_lidar(lidar);
    DriveEnv env(config);
    Run(env, steps / 10, scenarios, false);  // warm the map cache
    const Result plain = Run(env, steps, scenarios, false);
    const Result profiled = Run(env, steps, scenarios, true);
    const auto& t = env.timings();
    const double us = 1e6 / t.steps;
    std::printf(
        "lidar %-3s: %9.0f steps/s (%ld episodes); per step: physics %.2f us, traffic "
        "%.2f us, observation %.2f us (profiled run %.0f steps/s)\n",
        lidar ? "on" : "off", plain.steps_per_second, plain.episodes, t.physics * us,
        t.traffic * us, t.lidar * us, profiled.steps_per_second);
  }
  return 0;
}
