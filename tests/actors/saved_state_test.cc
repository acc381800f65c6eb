// An actor's saved state judged and made without the wire: what fits this actor, what it
// continues from given what the replay holds, and that a state made from a running actor's
// counts plans the resume that actor needs.

#include "actors/saved_state.h"

#include <gtest/gtest.h>

#include "actor_core_test_util.h"
#include "actors/actor_core.h"
#include "actors/actor_state_file.h"
#include "actors/collector.h"

namespace unthrottle::actors {
namespace {

using testing::Credit;
using testing::kAct;
using testing::kObs;
using testing::MakeConfig;
using testing::Transitions;

EnvSpec Spec() {
  EnvSpec spec;
  spec.name = "double_integrator";
  spec.obs_dim = kObs;
  spec.act_dim = kAct;
  return spec;
}

// A state of actor 2 of run "r" with two environments.
state::ActorState Saved() {
  state::ActorState saved;
  saved.set_run_id("r");
  saved.set_actor_id(2);
  saved.set_env_name("double_integrator");
  saved.set_obs_dim(kObs);
  saved.set_act_dim(kAct);
  saved.add_envs();
  saved.add_envs();
  return saved;
}

// A state that sent 15 transitions, the last 5 of them not acknowledged.
state::ActorState SavedWithUnacknowledged() {
  state::ActorState saved = Saved();
  saved.set_sent(15);
  state::SentBatch* kept = saved.add_unacknowledged();
  kept->set_sent_after(15);
  *kept->mutable_batch() = Transitions(5);
  kept->mutable_batch()->set_sent_before(10);
  return saved;
}

TEST(SavedStateTest, AStateOfAnotherRunActorOrEnvironmentDoesNotFitAndSaysWhy) {
  EXPECT_EQ(SavedStateMisfit(Saved(), "r", 2, Spec(), 2), std::nullopt);
  EXPECT_EQ(SavedStateMisfit(Saved(), "other", 2, Spec(), 2), "run r");
  EXPECT_EQ(SavedStateMisfit(Saved(), "r", 3, Spec(), 2), "actor 2");
  EXPECT_EQ(SavedStateMisfit(Saved(), "r", 2, Spec(), 3), "environment double_integrator x 2");
  EnvSpec wider = Spec();
  wider.obs_dim += 1;
  EXPECT_EQ(SavedStateMisfit(Saved(), "r", 2, wider, 2), "environment double_integrator x 2");
}

TEST(SavedStateTest, TheReplayLackingUnacknowledgedBatchesGetsThemAgain) {
  const std::optional<Resumption> exact = PlanResume(SavedWithUnacknowledged(), /*have=*/15);
  ASSERT_TRUE(exact);
  EXPECT_TRUE(exact->missing.empty());
  EXPECT_EQ(exact->log.sent(), 15u);
  const std::optional<Resumption> behind = PlanResume(SavedWithUnacknowledged(), /*have=*/10);
  ASSERT_TRUE(behind);
  ASSERT_EQ(behind->missing.size(), 1u);
  EXPECT_EQ(behind->missing[0].count(), 5u);
}

TEST(SavedStateTest, AReplayHoldingMoreOrLessThanTheStateCoversDoesNotFit) {
  EXPECT_FALSE(PlanResume(SavedWithUnacknowledged(), /*have=*/16)) << "more than it sent";
  EXPECT_FALSE(PlanResume(SavedWithUnacknowledged(), /*have=*/9)) << "before what it kept";
  state::ActorState short_count = SavedWithUnacknowledged();
  short_count.set_sent(20);  // the kept batches end at 15
  EXPECT_FALSE(PlanResume(short_count, 15));
}

TEST(SavedStateTest, AStateMadeFromAnActorPlansTheResumeItNeeds) {
  ActorCore core(MakeConfig(), /*actor_id=*/2, kObs, kAct);
  core.AcceptCredit(Credit(200, 0, 0, 0), {});
  core.Seal(Transitions(4), 4);
  core.Seal(Transitions(6), 10);
  core.AcceptCredit(Credit(200, 4, 4, 4), {});  // the replay took the first batch
  msg::PolicyWeights policy;
  policy.set_version(7);
  const state::ActorState saved =
      MakeSavedState("r", 2, Spec(), core, Collector::State{}, /*episodes=*/3, policy);
  EXPECT_EQ(saved.format_version(), kActorStateFormat);
  EXPECT_EQ(SavedStateMisfit(saved, "r", 2, Spec(), /*num_envs=*/0), std::nullopt);
  EXPECT_EQ(saved.sent(), 10u);
  EXPECT_EQ(saved.episodes(), 3u);
  EXPECT_EQ(saved.policy().version(), 7u);
  const std::optional<Resumption> resumption = PlanResume(saved, /*have=*/4);
  ASSERT_TRUE(resumption);
  ASSERT_EQ(resumption->missing.size(), 1u);
  EXPECT_EQ(resumption->missing[0].sent_before(), 4u);
  EXPECT_EQ(resumption->missing[0].count(), 6u);
}

}  // namespace
}  // namespace unthrottle::actors
