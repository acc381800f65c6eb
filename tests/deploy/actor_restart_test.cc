// Process mode survives an actor killed with SIGKILL: the launcher restarts it, it resumes
// from the replay's credit, the run completes, and the replay's counters prove that no batch
// arrived partially or twice.

#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <thread>

#include "deploy/launcher.h"
#include "tests/deploy/run_test_util.h"

namespace unthrottle::deploy {
namespace {

TEST(ActorRestart, KilledActorIsRestartedAndTheRunCompletesStoringEveryStepOnce) {
  testing::TempDir dir("actor-restart");
  const auto run_dir = dir.path() / "run";
  const int64_t steps = 10000;  // the kill lands at 800: most of the run is still ahead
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
    if (progress_steps > 800 && (victim = testing::FindRole(run_dir, "unthrottle-actor")) > 0)
      break;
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
  // The killed actor's last batch may still reach the replay after its successor started
  // from an older credit; the successor's copy of it is then refused as a repeat
  // (TransitionBatch.sent_before) and counted, never stored.
  EXPECT_LE(replay.at("duplicate_batches"), 1);
  const auto& learner = outcome.final_stats.at("learner").values();
  EXPECT_EQ(learner.at("updates"), steps - 300);
  EXPECT_EQ(learner.at("rejected_batches"), 0);
  ASSERT_FALSE(outcome.curve.empty());
  EXPECT_TRUE(outcome.curve.back().final());
}

}  // namespace
}  // namespace unthrottle::deploy
