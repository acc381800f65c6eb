// Process mode survives an actor killed with SIGKILL: the launcher restarts it, it resumes
// from the replay's credit, the run completes, and the replay's counters prove that no batch
// arrived partially or twice.

#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <fstream>
#include <thread>

#include "deploy/launcher.h"
#include "tests/deploy/run_test_util.h"

namespace unthrottle::deploy {
namespace {

// The pid of the actor process started for `run_dir`, or -1.
pid_t FindActor(const std::filesystem::path& run_dir) {
  for (const auto& entry : std::filesystem::directory_iterator("/proc")) {
    const std::string name = entry.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::ifstream in(entry.path() / "cmdline");
    std::string cmdline((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (cmdline.find("unthrottle-actor") != std::string::npos &&
        cmdline.find(run_dir.string()) != std::string::npos)
      return static_cast<pid_t>(std::stol(name));
  }
  return -1;
}

TEST(ActorRestart, KilledActorIsRestartedAndTheRunCompletesWithoutDuplicates) {
  testing::TempDir dir("actor-restart");
  const auto run_dir = dir.path() / "run";
  const int64_t steps = 4000;
  LaunchOptions options;
  options.config = testing::SmallToyRun(/*seed=*/9, steps, "process");
  options.run_dir = run_dir;
  std::atomic<uint64_t> progress_steps{0};
  options.on_progress = [&](const RunProgress& progress) { progress_steps = progress.env_steps; };

  RunOutcome outcome;
  std::thread run([&] { outcome = LaunchRun(options); });
  // Kill it once it is well into training.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  pid_t victim = -1;
  while (std::chrono::steady_clock::now() < deadline) {
    if (progress_steps > 800 && (victim = FindActor(run_dir)) > 0) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_GT(victim, 0) << "no actor process found for " << run_dir;
  ASSERT_EQ(kill(victim, SIGKILL), 0);
  run.join();

  ASSERT_TRUE(outcome.completed);
  EXPECT_EQ(outcome.actor_restarts, 1);
  const auto& replay = outcome.final_stats.at("replay").values();
  EXPECT_EQ(replay.at("inserted_total"), steps);
  EXPECT_EQ(replay.at("rejected_batches"), 0);
  EXPECT_EQ(replay.at("duplicate_batches"), 0);
  const auto& learner = outcome.final_stats.at("learner").values();
  EXPECT_EQ(learner.at("updates"), steps - 300);
  EXPECT_EQ(learner.at("rejected_batches"), 0);
  ASSERT_FALSE(outcome.curve.empty());
  EXPECT_TRUE(outcome.curve.back().final());
}

}  // namespace
}  // namespace unthrottle::deploy
