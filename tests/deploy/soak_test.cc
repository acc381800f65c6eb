// Soak: one process-mode run of a few minutes (a replay ring that wraps early, periodic replay
// snapshots, evaluations) while the resident memory of every role process is sampled from
// /proc/<pid>/status. After a warm-up, each role's memory must be flat: the least-squares
// slope of VmRSS over time stays below kMaxSlopeMiBPerMin. The slopes are printed.

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include "deploy/launcher.h"
#include "tests/deploy/run_test_util.h"

namespace unthrottle::deploy {
namespace {

using Clock = std::chrono::steady_clock;

constexpr auto kWarmUp = std::chrono::seconds(60);
constexpr auto kMeasure = std::chrono::seconds(100);
constexpr auto kSampleEvery = std::chrono::seconds(2);
// A leak of one small allocation per step (~100 bytes at ~1000 steps/s) is ~6 MiB/min.
constexpr double kMaxSlopeMiBPerMin = 2.0;

// VmRSS of `pid` in KiB, or -1 when it is gone.
long ResidentKiB(pid_t pid) {
  std::ifstream status("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(status, line))
    if (line.rfind("VmRSS:", 0) == 0) return std::stol(line.substr(6));
  return -1;
}

// Least-squares slope of (t, y), in y units per t unit.
double Slope(const std::vector<std::pair<double, double>>& points) {
  double st = 0, sy = 0, stt = 0, sty = 0;
  for (const auto& [t, y] : points) st += t, sy += y, stt += t * t, sty += t * y;
  const double n = static_cast<double>(points.size());
  return (n * sty - st * sy) / (n * stt - st * st);
}

TEST(Soak, EveryRoleKeepsItsMemoryFlatOverALongRun) {
  testing::TempDir dir("soak");
  LaunchOptions options;
  options.config = testing::SmallToyRun(/*seed=*/21, /*steps=*/100000000, "process");
  options.config.mutable_replay()->set_capacity(20000);
  options.config.mutable_replay()->set_snapshot_every_s(10);
  options.config.mutable_eval()->set_eval_every(20000);
  options.run_dir = dir.path() / "run";
  std::atomic<bool> interrupt{false};
  options.interrupt = &interrupt;
  std::atomic<uint64_t> steps{0};
  options.on_progress = [&](const RunProgress& progress) { steps = progress.env_steps; };

  RunOutcome outcome;
  std::thread run([&] { outcome = LaunchRun(options); });
  const std::map<std::string, std::string> roles = {{"replay", "unthrottle-replay"},
                                                    {"learner", "unthrottle-learner"},
                                                    {"evaluator", "unthrottle-evaluator"},
                                                    {"actor/0", "unthrottle-actor"}};
  std::map<std::string, std::vector<std::pair<double, double>>> samples;  // (min, MiB)
  const auto start = Clock::now();
  uint64_t steps_at_warm_up = 0;
  while (Clock::now() - start < kWarmUp + kMeasure) {
    std::this_thread::sleep_for(kSampleEvery);
    const auto elapsed = Clock::now() - start;
    if (elapsed < kWarmUp) {
      steps_at_warm_up = steps;
      continue;
    }
    const double minutes = std::chrono::duration<double>(elapsed).count() / 60.0;
    for (const auto& [role, executable] : roles) {
      const pid_t pid = testing::FindRole(options.run_dir, executable);
      const long kib = pid > 0 ? ResidentKiB(pid) : -1;
      if (kib > 0) samples[role].emplace_back(minutes, kib / 1024.0);
    }
  }
  const uint64_t steps_measured = steps - steps_at_warm_up;
  interrupt = true;
  run.join();
  EXPECT_TRUE(outcome.suspended) << "the interrupt cuts the run";
  EXPECT_TRUE(outcome.faults.empty());
  EXPECT_GT(steps_measured, 10000u) << "the run made progress while measured";
  std::printf("soak: %llu steps in the %lld s measured\n",
              static_cast<unsigned long long>(steps_measured),
              static_cast<long long>(kMeasure.count()));
  for (const auto& [role, executable] : roles) {
    const auto& points = samples[role];
    ASSERT_GE(points.size(), 20u) << role << " was not sampled";
    const double slope = Slope(points);
    std::printf("soak: %-9s VmRSS %7.1f -> %7.1f MiB, slope %+.3f MiB/min\n", role.c_str(),
                points.front().second, points.back().second, slope);
    EXPECT_LT(slope, kMaxSlopeMiBPerMin) << role << " grows";
  }
}

}  // namespace
}  // namespace unthrottle::deploy
