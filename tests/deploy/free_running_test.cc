// Free-running: two actors run ahead of the learner within max_step_lead and act with
// policies up to max_weight_lag updates old; the replay still keeps the measured ratio of
// updates to steps at updates_per_step.

#include <gtest/gtest.h>

#include <unistd.h>

#include "deploy/launcher.h"
#include "proto/wire/pubsub.h"
#include "proto/wire/topics.h"
#include "tests/deploy/run_test_util.h"

namespace unthrottle::deploy {
namespace {

TEST(FreeRunning, TwoActorsKeepTheMeasuredRatioWithinFivePercent) {
  testing::TempDir dir("free-running");
  const int64_t steps = 6000;
  config::RunConfig config = testing::SmallToyRun(/*seed=*/3, steps, "embedded");
  config.set_run_id("free-running-" + std::to_string(getpid()));
  config.mutable_actor()->set_num_actors(2);
  config.mutable_actor()->set_max_weight_lag(8);
  config.mutable_actor()->set_flush_transitions(8);
  config.mutable_replay()->set_max_step_lead(32);
  config.mutable_replay()->set_updates_per_step(0.5);
  // The replay's stats during the run, read as a monitor would.
  wire::ParticipantOptions watch;
  watch.run_id = config.run_id();
  watch.sender = "test";
  wire::Participant watcher(watch);
  wire::Subscriber<msg::Stats> stats(watcher, wire::kStatsTopic);

  LaunchOptions options;
  options.config = config;
  options.run_dir = dir.path() / "run";
  const RunOutcome outcome = LaunchRun(options);
  ASSERT_TRUE(outcome.completed);

  // Once the table is well past learning_starts (where the lead is small against what was
  // collected), every measurement stays within 5% of the target.
  int measured = 0;
  while (auto received = stats.Poll()) {
    if (received->message.role() != "replay") continue;
    const auto& values = received->message.values();
    if (values.at("inserted_total") - 300 < 1000) continue;
    ++measured;
    EXPECT_NEAR(values.at("measured_ratio"), 0.5, 0.5 * 0.05)
        << "at " << values.at("inserted_total") << " transitions";
  }
  EXPECT_GE(measured, 1);
  ASSERT_TRUE(outcome.final_stats.count("replay"));
  const auto& replay = outcome.final_stats.at("replay").values();
  EXPECT_EQ(replay.at("inserted_total"), steps);
  EXPECT_NEAR(replay.at("measured_ratio"), 0.5, 0.5 * 0.05);
  EXPECT_EQ(replay.at("rejected_batches"), 0);
  EXPECT_EQ(replay.at("transitions_gaps"), 0);
  // Both actors contributed.
  ASSERT_TRUE(outcome.final_stats.count("actor/0"));
  ASSERT_TRUE(outcome.final_stats.count("actor/1"));
  const double steps_0 = outcome.final_stats.at("actor/0").values().at("actor_steps");
  const double steps_1 = outcome.final_stats.at("actor/1").values().at("actor_steps");
  EXPECT_GT(steps_0, 0);
  EXPECT_GT(steps_1, 0);
  EXPECT_EQ(steps_0 + steps_1, steps);
  const auto& learner = outcome.final_stats.at("learner").values();
  EXPECT_EQ(learner.at("updates"), (steps - 300) * 0.5);
}

}  // namespace
}  // namespace unthrottle::deploy
