// A replay smaller than the run keeps working: the ring overwrites its oldest rows, the
// table stays at capacity, and the run completes with every transition counted once.

#include <gtest/gtest.h>

#include "deploy/launcher.h"
#include "tests/deploy/run_test_util.h"

namespace unthrottle::deploy {
namespace {

TEST(Capacity, ReplaySmallerThanTheRunOverwritesItsOldestRowsAndTheRunCompletes) {
  testing::TempDir dir("capacity");
  const int64_t steps = 2000;
  LaunchOptions options;
  options.config = testing::SmallToyRun(/*seed=*/4, steps, "embedded");
  options.config.mutable_replay()->set_capacity(500);
  options.run_dir = dir.path() / "run";
  const RunOutcome outcome = LaunchRun(options);
  ASSERT_TRUE(outcome.completed);
  const auto& replay = outcome.final_stats.at("replay").values();
  EXPECT_EQ(replay.at("capacity"), 500);
  EXPECT_EQ(replay.at("size"), 500);
  EXPECT_EQ(replay.at("rows_inserted"), steps);
  EXPECT_EQ(replay.at("inserted_total"), steps);
  EXPECT_EQ(replay.at("served"), steps - 300);
  EXPECT_EQ(outcome.final_stats.at("learner").values().at("updates"), steps - 300);
  ASSERT_FALSE(outcome.curve.empty());
  EXPECT_TRUE(outcome.curve.back().final());
}

}  // namespace
}  // namespace unthrottle::deploy
