#include "common/actor_step_tally.h"

#include <gtest/gtest.h>

#include <limits>
#include <string>

#include "proto/unthrottle/stats_keys.h"

namespace unthrottle {
namespace {

msg::Stats ActorStats(double steps) {
  msg::Stats stats;
  (*stats.mutable_values())[stats::kActorSteps] = steps;
  (*stats.mutable_values())[stats::kEpisodes] = 0;
  return stats;
}

msg::EpisodeSummary EpisodeEnd(uint32_t actor_id, uint64_t total_steps) {
  msg::EpisodeSummary episode;
  episode.set_actor_id(actor_id);
  episode.set_total_steps(total_steps);
  episode.set_length(300);
  return episode;
}

// The launcher's progress (RunProgress::env_steps) moves within an episode: an actor's stats,
// about once a second, count before the episode that holds those steps has ended.
TEST(ActorStepTallyTest, CountsAnActorsStepsFromItsStatsBeforeItsFirstEpisodeEnds) {
  ActorStepTally tally;
  EXPECT_EQ(tally.total(), 0u);
  tally.Note("actor/0", ActorStats(120));
  EXPECT_EQ(tally.total(), 120u);
  tally.Note("actor/0", ActorStats(245));
  EXPECT_EQ(tally.total(), 245u);
}

TEST(ActorStepTallyTest, SumsOverActorsTheLargestCountEachReported) {
  ActorStepTally tally;
  tally.Note("actor/0", ActorStats(450));
  // Actor 0's episode that ended at 300 arrives after its stats at 450.
  tally.Note(EpisodeEnd(/*actor_id=*/0, /*total_steps=*/300));
  EXPECT_EQ(tally.total(), 450u);
  tally.Note(EpisodeEnd(/*actor_id=*/1, /*total_steps=*/300));
  EXPECT_EQ(tally.total(), 750u);
  tally.Note("actor/1", ActorStats(380));
  EXPECT_EQ(tally.total(), 830u);
  // An episode end beyond the latest stats counts too.
  tally.Note(EpisodeEnd(/*actor_id=*/0, /*total_steps=*/600));
  EXPECT_EQ(tally.total(), 980u);
  // A restarted actor that reports fewer steps than before does not take the count back.
  tally.Note("actor/1", ActorStats(310));
  EXPECT_EQ(tally.total(), 980u);
}

TEST(ActorStepTallyTest, IgnoresOtherSendersAndStatsWithoutAStepCount) {
  ActorStepTally tally;
  for (const char* sender : {"learner", "replay", "evaluator", "actor/01", "actor/", "monitor"})
    tally.Note(sender, ActorStats(1000));
  msg::Stats no_steps;
  (*no_steps.mutable_values())[stats::kStepsPerS] = 900;
  tally.Note("actor/0", no_steps);
  tally.Note("actor/0", ActorStats(-1));
  tally.Note("actor/0", ActorStats(std::numeric_limits<double>::quiet_NaN()));
  EXPECT_EQ(tally.total(), 0u);
}

}  // namespace
}  // namespace unthrottle
