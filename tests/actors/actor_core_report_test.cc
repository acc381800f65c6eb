// The step report a restarted replay lacks: steps an actor took without sending a transition
// (its blame windows held them back) are reported by a batch with no transitions; a replay
// restarted from a snapshot taken before that report holds every transition but not those
// steps, and the actor must report them again, or the run's step count stalls short of it.

#include <gtest/gtest.h>

#include <chrono>

#include "actor_core_test_util.h"
#include "actors/actor_core.h"

namespace unthrottle::actors::testing {
namespace {

using Clock = ActorCore::Clock;
using std::chrono::seconds;

class RestartedReplayTest : public ::testing::Test {
 protected:
  // 4 transitions sent with 4 steps, then 6 more steps with every transition held back: a
  // report of 10 steps without transitions.
  void SetUp() override {
    core_.AcceptCredit(Credit(200, 0, 0, 0, /*instance=*/1), start_);
    ASSERT_TRUE(core_.Seal(Transitions(4), /*steps=*/4));
    const std::optional<msg::TransitionBatch> report = core_.Seal(Transitions(0), /*steps=*/10);
    ASSERT_TRUE(report) << "unreported steps are sent even without a transition";
    EXPECT_EQ(report->count(), 0u);
    EXPECT_EQ(report->actor_steps(), 10u);
    EXPECT_EQ(report->sent_before(), 4u);
    ASSERT_EQ(core_.sent(), 4u);
    ASSERT_EQ(core_.reported(), 10u);
  }

  ActorCore core_{MakeConfig(), /*actor_id=*/0, kObs, kAct};
  const Clock::time_point start_{};
};

TEST_F(RestartedReplayTest, OnItsFirstCreditNothingIsSentAgainButTheStepsAreReported) {
  // Restarted from a snapshot holding all 4 transitions and 4 steps.
  const msg::Credit restarted = Credit(200, 4, 4, 4, /*instance=*/2);
  ASSERT_EQ(core_.Classify(restarted, /*steps=*/10), ActorCore::CreditKind::kRestartedReplay);
  const std::optional<std::vector<msg::TransitionBatch>> missing = core_.Missing(4);
  ASSERT_TRUE(missing) << "the log reaches back to what the replay holds";
  EXPECT_TRUE(missing->empty());
  // What the actor sends after the (empty) resend: the steps the replay lacks.
  const msg::TransitionBatch report = core_.Report();
  EXPECT_EQ(report.count(), 0u);
  EXPECT_EQ(report.actor_id(), 0u);
  EXPECT_EQ(report.obs_dim(), static_cast<uint32_t>(kObs));
  EXPECT_EQ(report.act_dim(), static_cast<uint32_t>(kAct));
  EXPECT_EQ(report.actor_steps(), 10u);
  EXPECT_EQ(report.sent_before(), 4u) << "continues the stream where the replay stands";
}

TEST_F(RestartedReplayTest, ALostReportIsSentAgainAloneAfterTheStallAndStopsOnceHeld) {
  // The report after the restart was lost too: the replay holds the transitions, not the
  // steps, and does not move.
  core_.AcceptCredit(Credit(200, 4, 4, 4, /*instance=*/2), start_ + seconds(1));
  EXPECT_FALSE(core_.ResendIfStuck(start_ + seconds(5))) << "4 s since the replay moved";
  const std::optional<ActorCore::Resend> resend = core_.ResendIfStuck(start_ + seconds(6));
  ASSERT_TRUE(resend) << "steps reported but not held are a stall too";
  EXPECT_TRUE(resend->batches.empty()) << "the replay holds every transition";
  EXPECT_EQ(resend->report.count(), 0u);
  EXPECT_EQ(resend->report.actor_steps(), 10u);
  EXPECT_EQ(resend->report.sent_before(), 4u);
  EXPECT_FALSE(core_.ResendIfStuck(start_ + seconds(10))) << "sent again 4 s ago";
  EXPECT_TRUE(core_.ResendIfStuck(start_ + seconds(11))) << "still lacking, 5 s later";
  // The replay took the report: nothing more to send, however long the actor waits.
  core_.AcceptCredit(Credit(200, 10, 10, 4, /*instance=*/2), start_ + seconds(12));
  EXPECT_FALSE(core_.ResendIfStuck(start_ + seconds(60)));
  EXPECT_EQ(core_.resent(), 0u) << "no transition was sent twice";
}

}  // namespace
}  // namespace unthrottle::actors::testing
