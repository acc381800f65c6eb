// The actor's protocol decisions without the wire: what it does next, how far a step may go,
// the counts its batches carry, the resend after a stall, and the recovery from a restarted
// replay or a saved state.

#include "actors/actor_core.h"

#include <gtest/gtest.h>

#include <chrono>
#include <vector>

#include "actor_core_test_util.h"

namespace unthrottle::actors {
namespace {

using Clock = ActorCore::Clock;
using std::chrono::seconds;

using testing::Credit;
using testing::kAct;
using testing::kObs;
using testing::MakeConfig;
using testing::Transitions;

TEST(ActorCoreTest, WaitsForCreditThenStepsWithinItThenWaitsForTheRequiredPolicy) {
  ActorCore core(MakeConfig(), /*actor_id=*/0, kObs, kAct);
  EXPECT_EQ(core.Decide(/*steps=*/0, /*policy_version=*/0, false, false),
            ActorCore::Next::kWaitForCredit);
  core.AcceptCredit(Credit(/*max_actor_steps=*/101, 0, 0, 0), {});
  EXPECT_EQ(core.Decide(0, 0, false, false), ActorCore::Next::kStep);
  const ActorCore::StepPlan plan = core.PlanStep(/*steps=*/99, /*num_envs=*/4);
  EXPECT_EQ(plan.count, 2) << "two steps of credit left";
  EXPECT_EQ(plan.uniform, 1) << "step 100 is the last of learning_starts";
  EXPECT_EQ(core.Decide(101, 0, false, false), ActorCore::Next::kWaitForCredit);
  // 101 steps reported: update 1 is due and lockstep needs version 1.
  ASSERT_TRUE(core.Seal(Transitions(101), /*steps=*/101));
  core.AcceptCredit(Credit(102, 101, 101, 101), {});
  EXPECT_EQ(core.Decide(101, 0, false, false), ActorCore::Next::kWaitForWeights);
  EXPECT_EQ(core.Decide(101, 1, false, false), ActorCore::Next::kStep);
  EXPECT_EQ(*core.PolicyLag(0), 1);
}

TEST(ActorCoreTest, StopSuspendAndFinishComeInThatOrder) {
  ActorCore core(MakeConfig(), 0, kObs, kAct);
  msg::Credit last = Credit(1000, 1000, 1000, 1000);
  last.set_budget_exhausted(true);
  core.AcceptCredit(last, {});
  EXPECT_EQ(core.Decide(1000, 900, false, false), ActorCore::Next::kFinish);
  EXPECT_EQ(core.Decide(1000, 900, /*host_stop=*/true, /*save_on_stop=*/false),
            ActorCore::Next::kStop);
  EXPECT_EQ(core.Decide(1000, 900, true, /*save_on_stop=*/true), ActorCore::Next::kSuspend);
  msg::Control stop;
  stop.set_command(msg::Control::COMMAND_STOP);
  core.OnControl(stop);
  EXPECT_EQ(core.Decide(1000, 900, false, false), ActorCore::Next::kStop);
  msg::Control cut;
  cut.set_command(msg::Control::COMMAND_CUT);
  cut.set_update(42);
  core.OnControl(cut);
  EXPECT_EQ(core.Decide(1000, 900, false, false), ActorCore::Next::kSuspend);
  EXPECT_EQ(core.cut(), 42u);
}

TEST(ActorCoreTest, AFinishedActorStepsAgainWhenTheBudgetGrowsBack) {
  ActorCore core(MakeConfig(), 0, kObs, kAct);
  msg::Credit used = Credit(600, 1000, 600, 600);
  used.set_budget_exhausted(true);
  core.AcceptCredit(used, {});
  EXPECT_EQ(core.Decide(600, 900, false, false), ActorCore::Next::kFinish);
  // Another actor was declared lost: its unused credit comes to this one.
  core.AcceptCredit(Credit(650, 1000, 600, 600), {});
  EXPECT_EQ(core.Decide(600, 900, false, false), ActorCore::Next::kStep);
}

TEST(ActorCoreTest, ACreditThatShrankBelowTheStepsTakenIsTakenBackAndOnlyThat) {
  ActorCore core(MakeConfig(), 0, kObs, kAct);
  core.AcceptCredit(Credit(200, 0, 0, 0, /*instance=*/1), {});
  // Lost with 150 of 200 steps reported: cut back to 150 while the actor took 180.
  EXPECT_EQ(core.Classify(Credit(150, 300, 150, 150), /*steps=*/180),
            ActorCore::CreditKind::kTakenBack);
  // Cut back, but the actor had not stepped past it: nothing refused, nothing to redo.
  EXPECT_EQ(core.Classify(Credit(150, 300, 150, 150), /*steps=*/150), ActorCore::CreditKind::kSame);
  // A restarted replay's credit may be below the steps taken: it gets what it lacks instead.
  EXPECT_EQ(core.Classify(Credit(150, 300, 150, 150, /*instance=*/2), 180),
            ActorCore::CreditKind::kRestartedReplay);
  core.AcceptCredit(Credit(150, 300, 150, 150, /*instance=*/2), {});
  // Its credit grows from there (the resent steps raise it): never taken back.
  EXPECT_EQ(core.Classify(Credit(170, 320, 170, 170, /*instance=*/2), 180),
            ActorCore::CreditKind::kSame);
}

TEST(ActorCoreTest, CreditSilenceCountsFromTheLatestCredit) {
  ActorCore core(MakeConfig(), 0, kObs, kAct);
  const Clock::time_point start{};
  EXPECT_FALSE(core.CreditSilence(start + seconds(100))) << "no replay heard yet";
  core.AcceptCredit(Credit(200, 0, 0, 0), start);
  EXPECT_EQ(*core.CreditSilence(start + seconds(3)), seconds(3));
  core.AcceptCredit(Credit(200, 0, 0, 0), start + seconds(5));  // republished, unchanged
  EXPECT_EQ(*core.CreditSilence(start + seconds(65)), seconds(60));
}

TEST(ActorCoreTest, ABatchIsDueWhenFullOrWhenItsOldestUnreportedStepWaitedTheFlushTime) {
  config::RunConfig config = MakeConfig();
  config.mutable_actor()->set_flush_transitions(3);
  config.mutable_actor()->set_flush_ms(100);
  ActorCore core(config, 0, kObs, kAct);
  const Clock::time_point start{};
  using std::chrono::milliseconds;
  EXPECT_FALSE(core.FlushDue(/*steps_before=*/0, /*pending=*/1, start));
  EXPECT_FALSE(core.FlushDue(1, 2, start + milliseconds(99))) << "the first step's age counts";
  EXPECT_TRUE(core.FlushDue(2, 2, start + milliseconds(100)));
  EXPECT_TRUE(core.FlushDue(2, 3, start + milliseconds(1))) << "full";
  ASSERT_TRUE(core.Seal(Transitions(3), /*steps=*/3));
  // Everything reported: the next step starts a new age.
  EXPECT_FALSE(core.FlushDue(3, 1, start + milliseconds(150)));
  EXPECT_FALSE(core.FlushDue(4, 2, start + milliseconds(249)));
  EXPECT_TRUE(core.FlushDue(5, 2, start + milliseconds(250)));
}

TEST(ActorCoreTest, SealedBatchesCarryTheStepsAndContinueTheStream) {
  ActorCore core(MakeConfig(), /*actor_id=*/3, kObs, kAct);
  EXPECT_FALSE(core.Seal(msg::TransitionBatch(), /*steps=*/0)) << "nothing to say";
  const msg::TransitionBatch first = *core.Seal(Transitions(5), /*steps=*/5);
  EXPECT_EQ(first.actor_id(), 3u);
  EXPECT_EQ(first.obs_dim(), static_cast<uint32_t>(kObs));
  EXPECT_EQ(first.actor_steps(), 5u);
  EXPECT_EQ(first.sent_before(), 0u);
  // Steps held back (blame windows): a batch with no transition still reports them.
  const msg::TransitionBatch report = *core.Seal(msg::TransitionBatch(), /*steps=*/8);
  EXPECT_EQ(report.count(), 0u);
  EXPECT_EQ(report.actor_steps(), 8u);
  const msg::TransitionBatch second = *core.Seal(Transitions(3), /*steps=*/8);
  EXPECT_EQ(second.sent_before(), 5u);
  EXPECT_EQ(core.sent(), 8u);
  EXPECT_EQ(core.reported(), 8u);
  EXPECT_EQ(core.Report().actor_steps(), 8u);
  EXPECT_EQ(core.Report().sent_before(), 8u);
}

TEST(ActorCoreTest, ResendsWhatTheReplayLacksOnlyAfterAStallAndNotMoreOften) {
  ActorCore core(MakeConfig(), 0, kObs, kAct);
  const Clock::time_point start{};
  core.AcceptCredit(Credit(200, 0, 0, 0), start);
  core.Seal(Transitions(4), 4);
  core.Seal(Transitions(6), 10);
  // The replay took the first batch; the second was lost.
  core.AcceptCredit(Credit(200, 4, 4, 4), start + seconds(1));
  EXPECT_FALSE(core.ResendIfStuck(start + seconds(5))) << "4 s since the replay moved";
  const std::optional<ActorCore::Resend> resend = core.ResendIfStuck(start + seconds(6));
  ASSERT_TRUE(resend);
  ASSERT_EQ(resend->batches.size(), 1u);
  EXPECT_EQ(resend->batches[0].sent_before(), 4u);
  EXPECT_EQ(resend->report.actor_steps(), 10u);
  EXPECT_FALSE(core.ResendIfStuck(start + seconds(10))) << "sent again 4 s ago";
  core.AcceptCredit(Credit(200, 10, 10, 10), start + seconds(11));
  EXPECT_FALSE(core.ResendIfStuck(start + seconds(30))) << "the replay holds everything";
}

TEST(ActorCoreTest, ANewReaderGetsWhatARestartedReplayLacksAtOnceUntilItHoldsEverything) {
  ActorCore core(MakeConfig(), 0, kObs, kAct);
  const Clock::time_point start{};
  EXPECT_FALSE(core.ResendToNewReader(start, /*replay_readers=*/1)) << "the first call notes";
  core.AcceptCredit(Credit(200, 0, 0, 0, /*instance=*/1), start);
  core.Seal(Transitions(4), 4);
  core.Seal(Transitions(6), 10);
  core.AcceptCredit(Credit(200, 4, 4, 4, /*instance=*/1), start);
  EXPECT_FALSE(core.ResendToNewReader(start, 2)) << "no restart: the stall rule decides";
  // The replay restarted holding 4; the dead one's reader is gone, the new one's appears.
  core.AcceptCredit(Credit(200, 4, 4, 4, /*instance=*/2), start + seconds(1));
  EXPECT_FALSE(core.ResendToNewReader(start + seconds(1), 1)) << "fewer readers";
  const std::optional<ActorCore::Resend> resend = core.ResendToNewReader(start + seconds(1), 2);
  ASSERT_TRUE(resend);
  ASSERT_EQ(resend->batches.size(), 1u);
  EXPECT_EQ(resend->batches[0].sent_before(), 4u);
  EXPECT_EQ(resend->report.actor_steps(), 10u);
  EXPECT_FALSE(core.ResendToNewReader(start + seconds(1), 3)) << "once per restart";
  EXPECT_FALSE(core.ResendIfStuck(start + seconds(5))) << "the stall counts from that resend";
  // Another restart, and the replay held everything before its reader appeared.
  core.AcceptCredit(Credit(200, 4, 4, 4, /*instance=*/3), start + seconds(7));
  core.AcceptCredit(Credit(200, 10, 10, 10, /*instance=*/3), start + seconds(7));
  core.ResendToNewReader(start + seconds(7), 1);
  EXPECT_FALSE(core.ResendToNewReader(start + seconds(7), 2));
}

TEST(ActorCoreTest, ARestartedReplayGetsWhatItLacksOrTheActorStartsOverWhereItStands) {
  ActorCore core(MakeConfig(), 0, kObs, kAct);
  core.AcceptCredit(Credit(200, 0, 0, 0, /*instance=*/1), {});
  core.Seal(Transitions(4), 4);
  core.Seal(Transitions(6), 10);
  const msg::Credit restarted = Credit(200, 4, 4, 4, /*instance=*/2);
  EXPECT_EQ(core.Classify(restarted, /*steps=*/10), ActorCore::CreditKind::kRestartedReplay);
  EXPECT_EQ(core.Classify(Credit(200, 4, 4, 4, /*instance=*/1), 10), ActorCore::CreditKind::kSame);
  const std::optional<std::vector<msg::TransitionBatch>> missing = core.Missing(4);
  ASSERT_TRUE(missing);
  ASSERT_EQ(missing->size(), 1u);
  EXPECT_EQ((*missing)[0].count(), 6u);
  EXPECT_FALSE(core.Missing(5)) << "not at a batch boundary";
  core.StartOverAt(7);
  EXPECT_EQ(core.sent(), 7u);
  EXPECT_EQ(core.reported(), 7u);
  EXPECT_EQ(core.started_over(), 1u);
  EXPECT_EQ(core.Seal(Transitions(1), 8)->sent_before(), 7u);
}

TEST(ActorCoreTest, AdoptingASavedStateContinuesItsCountsAndItsUnacknowledgedBatches) {
  ActorCore core(MakeConfig(), 0, kObs, kAct);
  ResendLog saved(ActorCore::kResendLogBytes);
  saved.Reset(10);
  msg::TransitionBatch unacknowledged = Transitions(5);
  unacknowledged.set_sent_before(10);
  saved.Add(unacknowledged, 15);
  core.Adopt(/*sent=*/15, /*steps=*/17, std::move(saved));
  EXPECT_EQ(core.Classify(Credit(200, 10, 10, 10), 17), ActorCore::CreditKind::kFirst);
  ASSERT_TRUE(core.Missing(10));
  EXPECT_EQ(core.Missing(10)->size(), 1u);
  core.CountResent(*core.Missing(10));
  EXPECT_EQ(core.resent(), 5u);
  const msg::TransitionBatch next = *core.Seal(Transitions(2), 19);
  EXPECT_EQ(next.sent_before(), 15u);
  EXPECT_EQ(core.Report().actor_steps(), 19u);
}

}  // namespace
}  // namespace unthrottle::actors
