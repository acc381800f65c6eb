#include "replay/replay_core.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <vector>

#include "tests/replay/test_data.h"

namespace unthrottle::replay {
namespace {

using test_data::kObsDim;
using test_data::MakeBatch;
using test_data::MakeConfig;
using ::testing::HasSubstr;

msg::SampleRequest Request(uint64_t index, uint32_t batch_size = 4) {
  msg::SampleRequest request;
  request.set_request_index(index);
  request.set_batch_size(batch_size);
  return request;
}

// The steps stored, in ring order from slot 0, read back from the reward column.
std::vector<uint64_t> StoredSteps(const ReplayCore& core) {
  const ColumnView reward = core.table().Columns()[2];
  const auto* values = reinterpret_cast<const float*>(reward.data);
  std::vector<uint64_t> steps;
  for (uint64_t slot = 0; slot < core.table().size(); ++slot)
    steps.push_back(static_cast<uint64_t>(values[slot]) % 100000);
  return steps;
}

TEST(ReplayCoreTest, BadBatchesAreRejectedAndCountedAndTheGoodOnesAroundThemKept) {
  ReplayCore core(MakeConfig(/*capacity=*/100));
  ASSERT_EQ(core.Admit(MakeBatch(/*actor=*/0, /*first_step=*/1, /*count=*/2)).admission,
            Admission::kInserted);

  msg::TransitionBatch nan = MakeBatch(/*actor=*/0, /*first_step=*/3, /*count=*/2);
  nan.set_reward(1, std::numeric_limits<float>::quiet_NaN());
  AdmitResult result = core.Admit(nan);
  EXPECT_EQ(result.admission, Admission::kRejected);
  EXPECT_THAT(result.reason, HasSubstr("reward row 1"));
  ASSERT_EQ(core.Admit(MakeBatch(/*actor=*/0, /*first_step=*/3, /*count=*/2)).admission,
            Admission::kInserted);

  result =
      core.Admit(MakeBatch(/*actor=*/0, /*first_step=*/5, /*count=*/2, /*obs_dim=*/kObsDim + 2));
  EXPECT_EQ(result.admission, Admission::kRejected);
  EXPECT_THAT(result.reason, HasSubstr("obs_dim"));
  ASSERT_EQ(core.Admit(MakeBatch(/*actor=*/0, /*first_step=*/5, /*count=*/2)).admission,
            Admission::kInserted);

  msg::TransitionBatch blame = MakeBatch(/*actor=*/0, /*first_step=*/7, /*count=*/2);
  blame.set_blame(0, 2.0f);
  result = core.Admit(blame);
  EXPECT_EQ(result.admission, Admission::kRejected);
  EXPECT_THAT(result.reason, HasSubstr("blame row 0"));
  ASSERT_EQ(core.Admit(MakeBatch(/*actor=*/0, /*first_step=*/7, /*count=*/2)).admission,
            Admission::kInserted);

  msg::TransitionBatch short_batch = MakeBatch(/*actor=*/0, /*first_step=*/9, /*count=*/2);
  short_batch.set_count(3);
  short_batch.set_actor_steps(11);
  result = core.Admit(short_batch);
  EXPECT_EQ(result.admission, Admission::kRejected);
  EXPECT_THAT(result.reason, HasSubstr("expected count 3"));
  ASSERT_EQ(core.Admit(MakeBatch(/*actor=*/0, /*first_step=*/9, /*count=*/2)).admission,
            Admission::kInserted);

  EXPECT_EQ(core.counters().rejected_batches, 4u);
  EXPECT_EQ(core.counters().accepted_batches, 5u);
  EXPECT_EQ(core.limiter().inserted_total(), 10u);
  EXPECT_EQ(StoredSteps(core), (std::vector<uint64_t>{1, 2, 3, 4, 5, 6, 7, 8, 9, 10}));
}

TEST(ReplayCoreTest, RejectsARepeatedBatchAsDuplicate) {
  ReplayCore core(MakeConfig(/*capacity=*/100));
  const msg::TransitionBatch batch = MakeBatch(/*actor=*/0, /*first_step=*/1, /*count=*/3);
  ASSERT_EQ(core.Admit(batch).admission, Admission::kInserted);
  const AdmitResult again = core.Admit(batch);
  EXPECT_EQ(again.admission, Admission::kDuplicate);
  EXPECT_THAT(again.reason, HasSubstr("3 transitions of actor 0 sent after 3 steps, of which 3 "
                                      "are stored already"));
  EXPECT_EQ(core.counters().duplicate_batches, 1u);
  EXPECT_EQ(core.table().size(), 3u);
  EXPECT_EQ(core.limiter().inserted_total(), 3u);
}

TEST(ReplayCoreTest, RejectsAPartlyRepeatedBatchWhole) {
  ReplayCore core(MakeConfig(/*capacity=*/100));
  ASSERT_EQ(core.Admit(MakeBatch(/*actor=*/0, /*first_step=*/1, /*count=*/3)).admission,
            Admission::kInserted);
  // An actor restarted from an older credit resends steps 2..5.
  EXPECT_EQ(core.Admit(MakeBatch(/*actor=*/0, /*first_step=*/2, /*count=*/4)).admission,
            Admission::kDuplicate);
  EXPECT_EQ(StoredSteps(core), (std::vector<uint64_t>{1, 2, 3}));
  EXPECT_EQ(core.Admit(MakeBatch(/*actor=*/0, /*first_step=*/4, /*count=*/2)).admission,
            Admission::kInserted);
  EXPECT_EQ(StoredSteps(core), (std::vector<uint64_t>{1, 2, 3, 4, 5}));
}

TEST(ReplayCoreTest, SequencesAreKeptPerActor) {
  ReplayCore core(MakeConfig(/*capacity=*/100, /*learning_starts=*/0, /*updates_per_step=*/1.0,
                             /*max_step_lead=*/10, /*total_steps=*/1000, /*num_actors=*/2));
  EXPECT_EQ(core.Admit(MakeBatch(/*actor=*/0, /*first_step=*/1, /*count=*/2)).admission,
            Admission::kInserted);
  EXPECT_EQ(core.Admit(MakeBatch(/*actor=*/1, /*first_step=*/1, /*count=*/2)).admission,
            Admission::kInserted);
  EXPECT_EQ(core.limiter().actor_inserted(0), 2u);
  EXPECT_EQ(core.limiter().actor_inserted(1), 2u);
}

TEST(ReplayCoreTest, AcceptsTransitionsAnActorHeldBackAndSendsLater) {
  ReplayCore core(MakeConfig(/*capacity=*/100));
  // Steps 1 and 2 sent after 5 steps: 3..5 are held back (a blame window) ...
  msg::TransitionBatch early = MakeBatch(/*actor=*/0, /*first_step=*/1, /*count=*/2);
  early.set_actor_steps(5);
  ASSERT_EQ(core.Admit(early).admission, Admission::kInserted);
  // ... and sent with step 6 once released.
  ASSERT_EQ(core.Admit(MakeBatch(/*actor=*/0, /*first_step=*/3, /*count=*/4)).admission,
            Admission::kInserted);
  EXPECT_EQ(core.counters().duplicate_batches, 0u);
  EXPECT_EQ(StoredSteps(core), (std::vector<uint64_t>{1, 2, 3, 4, 5, 6}));
  EXPECT_EQ(core.CreditFor(0).actor_inserted(), 6u);
}

// The newest transitions of a running episode wait in the actor's blame window: the
// request is served on the steps reported and sampled from the rows stored.
TEST(ReplayCoreTest, ServesOnReportedStepsFromTheStoredRowsOnly) {
  ReplayCore core(MakeConfig(/*capacity=*/100, /*learning_starts=*/5));
  msg::TransitionBatch left = MakeBatch(/*actor=*/0, /*first_step=*/1, /*count=*/2);
  left.set_actor_steps(6);  // steps 3..6 held back
  ASSERT_EQ(core.AddRequest(Request(1, /*batch_size=*/64)), std::nullopt);
  ASSERT_EQ(core.Admit(left).admission, Admission::kInserted);
  msg::SampleBatch batch;
  ASSERT_TRUE(core.ServeNext(&batch));
  EXPECT_EQ(batch.env_steps(), 6u);
  for (float reward : batch.reward()) EXPECT_TRUE(reward == 1.0f || reward == 2.0f) << reward;
  EXPECT_EQ(core.CreditFor(0).collected_total(), 6u);
  EXPECT_EQ(core.CreditFor(0).actor_collected(), 6u);
  EXPECT_EQ(core.CreditFor(0).inserted_total(), 2u);
  EXPECT_EQ(core.CreditFor(0).max_actor_steps(), 7u);
  // A report without transitions (nothing left the window at step 7) paces request 2.
  msg::TransitionBatch report = MakeBatch(/*actor=*/0, /*first_step=*/3, /*count=*/0);
  report.set_actor_steps(7);
  report.set_sent_before(2);
  ASSERT_EQ(core.AddRequest(Request(2)), std::nullopt);
  EXPECT_FALSE(core.ServeNext(&batch));
  ASSERT_EQ(core.Admit(report).admission, Admission::kInserted);
  ASSERT_TRUE(core.ServeNext(&batch));
  EXPECT_EQ(batch.env_steps(), 7u);
  EXPECT_EQ(core.table().size(), 2u);
}

TEST(ReplayCoreTest, RejectsAReportOfStepsPastTotalSteps) {
  ReplayCore core(MakeConfig(/*capacity=*/100, /*learning_starts=*/0, /*updates_per_step=*/1.0,
                             /*max_step_lead=*/1, /*total_steps=*/5));
  msg::TransitionBatch claims = MakeBatch(/*actor=*/0, /*first_step=*/1, /*count=*/1);
  claims.set_actor_steps(6);
  const AdmitResult result = core.Admit(claims);
  EXPECT_EQ(result.admission, Admission::kRejected);
  EXPECT_THAT(result.reason, HasSubstr("reports 6 steps"));
  EXPECT_EQ(core.table().size(), 0u);
  EXPECT_EQ(core.limiter().collected_total(), 0u);
}

TEST(ReplayCoreTest, RejectsABatchThatWouldPassTotalSteps) {
  ReplayCore core(MakeConfig(/*capacity=*/100, /*learning_starts=*/0, /*updates_per_step=*/1.0,
                             /*max_step_lead=*/1, /*total_steps=*/5));
  const AdmitResult result = core.Admit(MakeBatch(/*actor=*/0, /*first_step=*/1, /*count=*/6));
  EXPECT_EQ(result.admission, Admission::kRejected);
  EXPECT_THAT(result.reason, HasSubstr("past total_steps 5"));
  EXPECT_EQ(core.table().size(), 0u);
}

TEST(ReplayCoreTest, ServesARequestOnlyOnceEnoughIsInsertedWithEnvStepsThen) {
  ReplayCore core(MakeConfig(/*capacity=*/100, /*learning_starts=*/3, /*updates_per_step=*/1.0,
                             /*max_step_lead=*/5));
  msg::SampleBatch batch;
  ASSERT_EQ(core.AddRequest(Request(1, /*batch_size=*/8)), std::nullopt);
  EXPECT_EQ(core.limiter().learner_waits(), 1u);
  ASSERT_EQ(core.Admit(MakeBatch(/*actor=*/0, /*first_step=*/1, /*count=*/3)).admission,
            Admission::kInserted);
  EXPECT_FALSE(core.ServeNext(&batch));
  ASSERT_EQ(core.Admit(MakeBatch(/*actor=*/0, /*first_step=*/4, /*count=*/2)).admission,
            Admission::kInserted);
  ASSERT_TRUE(core.ServeNext(&batch));
  EXPECT_EQ(batch.request_index(), 1u);
  EXPECT_EQ(batch.batch_size(), 8u);
  EXPECT_EQ(batch.env_steps(), 5u);
  EXPECT_EQ(batch.reward_size(), 8);
  EXPECT_FALSE(core.ServeNext(&batch));
  EXPECT_EQ(core.pending_requests(), 0u);
}

TEST(ReplayCoreTest, WaitsForStepsExactlyWhileNoRequestCouldBeServedWithoutABatch) {
  ReplayCore core(MakeConfig(/*capacity=*/100, /*learning_starts=*/3, /*updates_per_step=*/1.0,
                             /*max_step_lead=*/5));
  msg::SampleBatch batch;
  EXPECT_TRUE(core.WaitsForSteps()) << "an empty table";
  ASSERT_EQ(core.Admit(MakeBatch(/*actor=*/0, /*first_step=*/1, /*count=*/3)).admission,
            Admission::kInserted);
  EXPECT_TRUE(core.WaitsForSteps()) << "request 1 needs learning_starts + 1 = 4 steps";
  ASSERT_EQ(core.Admit(MakeBatch(/*actor=*/0, /*first_step=*/4, /*count=*/2)).admission,
            Admission::kInserted);
  EXPECT_FALSE(core.WaitsForSteps()) << "5 steps: requests 1 and 2 can be served";
  for (uint64_t k = 1; k <= 2; ++k) {
    ASSERT_EQ(core.AddRequest(Request(k)), std::nullopt);
    ASSERT_TRUE(core.ServeNext(&batch));
  }
  EXPECT_TRUE(core.WaitsForSteps()) << "request 3 needs a sixth step";
  // Whatever comes now without a batch is not served: the claim WaitsForSteps makes.
  ASSERT_EQ(core.AddRequest(Request(3)), std::nullopt);
  ASSERT_EQ(core.AddRequest(Request(5)), std::nullopt);
  EXPECT_FALSE(core.ServeNext(&batch));
  msg::SampleRequest repeat = Request(2);
  repeat.set_repeat(true);
  ASSERT_EQ(core.AddRequest(repeat), std::nullopt);
  EXPECT_FALSE(core.WaitsForSteps()) << "a repeat is served at once";
  ASSERT_TRUE(core.ServeNext(&batch));
  EXPECT_EQ(batch.request_index(), 2u);
  EXPECT_TRUE(core.WaitsForSteps());
  ASSERT_EQ(core.Admit(MakeBatch(/*actor=*/0, /*first_step=*/6, /*count=*/1)).admission,
            Admission::kInserted);
  EXPECT_FALSE(core.WaitsForSteps());
  ASSERT_TRUE(core.ServeNext(&batch));
  EXPECT_EQ(batch.request_index(), 3u);
}

TEST(ReplayCoreTest, IgnoresRepeatedAndMalformedRequests) {
  ReplayCore core(MakeConfig(/*capacity=*/100));
  ASSERT_EQ(core.Admit(MakeBatch(/*actor=*/0, /*first_step=*/1, /*count=*/1)).admission,
            Admission::kInserted);
  ASSERT_EQ(core.AddRequest(Request(1)), std::nullopt);
  EXPECT_THAT(core.AddRequest(Request(1)).value_or(""), HasSubstr("already received"));
  msg::SampleBatch batch;
  ASSERT_TRUE(core.ServeNext(&batch));
  EXPECT_THAT(core.AddRequest(Request(1)).value_or(""), HasSubstr("already served"));
  EXPECT_THAT(core.AddRequest(Request(0)).value_or(""), HasSubstr("request_index must be >= 1"));
  EXPECT_TRUE(core.AddRequest(Request(2, /*batch_size=*/0)).has_value());
  EXPECT_TRUE(core.AddRequest(Request(2, kMaxSampleBatchSize + 1)).has_value());
  EXPECT_EQ(core.counters().stale_requests, 2u);
  EXPECT_EQ(core.counters().rejected_requests, 3u);
  EXPECT_EQ(core.pending_requests(), 0u);
}

TEST(ReplayCoreTest, CreditTellsEachActorWhereTheTableStands) {
  ReplayCore core(MakeConfig(/*capacity=*/100, /*learning_starts=*/4, /*updates_per_step=*/1.0,
                             /*max_step_lead=*/2, /*total_steps=*/50, /*num_actors=*/2));
  ASSERT_EQ(core.Admit(MakeBatch(/*actor=*/1, /*first_step=*/1, /*count=*/2)).admission,
            Admission::kInserted);
  const msg::Credit credit = core.CreditFor(1);
  EXPECT_EQ(credit.actor_id(), 1u);
  EXPECT_EQ(credit.max_actor_steps(), 3u);  // G = 4 + 1 + 1 = 6, split 3 / 3
  EXPECT_EQ(credit.inserted_total(), 2u);
  EXPECT_EQ(credit.actor_inserted(), 2u);
  EXPECT_FALSE(credit.budget_exhausted());
  EXPECT_EQ(core.CreditFor(0).actor_inserted(), 0u);
}

TEST(ReplayCoreTest, ASilentActorIsDeclaredLostOnceAndItsUnusedCreditGoesToTheOther) {
  ReplayCore core(MakeConfig(/*capacity=*/100, /*learning_starts=*/0, /*updates_per_step=*/1.0,
                             /*max_step_lead=*/20, /*total_steps=*/100, /*num_actors=*/2));
  using std::chrono::seconds;
  const ReplayCore::Clock::time_point start{};
  // G = 0 + 1 + 20 - 1 = 20, split 10 / 10.
  ASSERT_EQ(core.Admit(MakeBatch(/*actor=*/0, /*first_step=*/1, /*count=*/5)).admission,
            Admission::kInserted);
  ASSERT_EQ(core.Admit(MakeBatch(/*actor=*/1, /*first_step=*/1, /*count=*/3)).admission,
            Admission::kInserted);
  core.HeardFrom(0, start);
  core.HeardFrom(1, start);
  EXPECT_TRUE(core.DeclareLost(start + seconds(9), seconds(10)).empty());
  core.HeardFrom(0, start + seconds(9));
  const std::vector<ReplayCore::LostActor> lost =
      core.DeclareLost(start + seconds(10), seconds(10));
  ASSERT_EQ(lost.size(), 1u);
  EXPECT_EQ(lost[0].actor_id, 1u);
  EXPECT_EQ(lost[0].credit_returned, 7u);
  EXPECT_TRUE(core.lost(1));
  EXPECT_FALSE(core.lost(0));
  EXPECT_EQ(core.CreditFor(1).max_actor_steps(), 3u) << "cut back to the steps it reported";
  EXPECT_EQ(core.CreditFor(0).max_actor_steps(), 17u);
  EXPECT_TRUE(core.DeclareLost(start + seconds(60), seconds(100)).empty()) << "once only";
  EXPECT_EQ(core.actors_lost(), 1u);
}

TEST(ReplayCoreTest, AnActorNeverHeardFromIsDeclaredLostOnceItsStartGraceIsOver) {
  ReplayCore core(MakeConfig(/*capacity=*/100, 0, 1.0, 20, 100, /*num_actors=*/2));
  using std::chrono::seconds;
  const ReplayCore::Clock::time_point start{};
  EXPECT_TRUE(core.DeclareLost(start + seconds(100), seconds(10)).empty()) << "not watched yet";
  core.StartWatch(start + seconds(100), seconds(60));
  core.HeardFrom(0, start + seconds(155));
  EXPECT_TRUE(core.DeclareLost(start + seconds(159), seconds(10)).empty());
  core.HeardFrom(0, start + seconds(159));
  const std::vector<ReplayCore::LostActor> lost =
      core.DeclareLost(start + seconds(160), seconds(10));
  ASSERT_EQ(lost.size(), 1u);
  EXPECT_EQ(lost[0].actor_id, 1u);
  EXPECT_TRUE(lost[0].never_heard);
  EXPECT_EQ(lost[0].credit_returned, 10u);
  EXPECT_EQ(core.CreditFor(0).max_actor_steps(), 20u) << "the whole allowance";
}

TEST(ReplayCoreTest, ALostActorBackIsRefusedBeyondItsCutBackCreditAndAcceptedWithinIt) {
  ReplayCore core(MakeConfig(/*capacity=*/100, /*learning_starts=*/0, /*updates_per_step=*/1.0,
                             /*max_step_lead=*/20, /*total_steps=*/100, /*num_actors=*/2));
  const ReplayCore::Clock::time_point start{};
  ASSERT_EQ(core.Admit(MakeBatch(0, 1, 5)).admission, Admission::kInserted);
  ASSERT_EQ(core.Admit(MakeBatch(1, 1, 3)).admission, Admission::kInserted);
  core.HeardFrom(1, start);
  ASSERT_EQ(core.DeclareLost(start + std::chrono::seconds(10), std::chrono::seconds(10)).size(),
            1u);
  // Steps 4..8 were taken within the old credit of 10 and sent while the link was down.
  EXPECT_TRUE(core.HeardFrom(1, start + std::chrono::seconds(30))) << "it was lost";
  EXPECT_FALSE(core.lost(1));
  msg::TransitionBatch late = MakeBatch(1, 4, 5);
  late.set_sent_before(3);
  const AdmitResult refused = core.Admit(late);
  EXPECT_EQ(refused.admission, Admission::kRejected);
  EXPECT_THAT(refused.reason, HasSubstr("declared lost"));
  EXPECT_EQ(core.counters().beyond_credit_batches, 1u);
  EXPECT_EQ(core.counters().rejected_batches, 0u);
  EXPECT_EQ(core.limiter().actor_inserted(1), 3u);
  EXPECT_EQ(core.limiter().collected_total(), 8u) << "nothing of it counted";
  // It takes part again: the next room (one served request) goes to it, the least credited.
  ASSERT_EQ(core.AddRequest(Request(1)), std::nullopt);
  msg::SampleBatch served;
  ASSERT_TRUE(core.ServeNext(&served));
  EXPECT_EQ(core.CreditFor(1).max_actor_steps(), 4u);
  // Started over from its 3 stored transitions, its next step is within that credit.
  msg::TransitionBatch again = MakeBatch(1, 4, 1);
  again.set_sent_before(3);
  EXPECT_EQ(core.Admit(again).admission, Admission::kInserted);
  EXPECT_EQ(core.limiter().actor_inserted(1), 4u);
}

// One actor and one learner following the protocol in lockstep against the core; returns
// every served batch.
std::vector<msg::SampleBatch> RunLockstep(const config::RunConfig& config) {
  ReplayCore core(config);
  const uint64_t ls = config.replay().learning_starts();
  const uint64_t updates = config.total_steps() - ls;
  std::vector<msg::SampleBatch> served;
  uint64_t steps = 0;
  uint64_t requested = 0;
  while (served.size() < updates) {
    // The learner keeps two requests in flight.
    while (requested < updates && requested < served.size() + 2) {
      EXPECT_EQ(core.AddRequest(Request(++requested)), std::nullopt);
    }
    const msg::Credit credit = core.CreditFor(0);
    if (steps < credit.max_actor_steps()) {
      ++steps;
      EXPECT_EQ(core.Admit(MakeBatch(/*actor=*/0, steps, /*count=*/1)).admission,
                Admission::kInserted);
    }
    msg::SampleBatch batch;
    while (core.ServeNext(&batch)) served.push_back(batch);
  }
  return served;
}

TEST(ReplayCoreTest, LockstepServesRequestKWithLearningStartsPlusKTransitions) {
  const config::RunConfig config =
      MakeConfig(/*capacity=*/16, /*learning_starts=*/5, /*updates_per_step=*/1.0,
                 /*max_step_lead=*/1, /*total_steps=*/40);
  const std::vector<msg::SampleBatch> served = RunLockstep(config);
  ASSERT_EQ(served.size(), 35u);
  for (size_t i = 0; i < served.size(); ++i) {
    EXPECT_EQ(served[i].request_index(), i + 1);
    EXPECT_EQ(served[i].env_steps(), 5 + i + 1);
    // Only rows that existed when the request was served.
    for (float reward : served[i].reward()) EXPECT_LE(reward, static_cast<float>(5 + i + 1));
  }
}

TEST(ReplayCoreTest, LockstepIsBitIdenticalForTheSameSeed) {
  config::RunConfig config = MakeConfig(/*capacity=*/16, /*learning_starts=*/5,
                                        /*updates_per_step=*/1.0, /*max_step_lead=*/1,
                                        /*total_steps=*/40);
  auto bytes = [](const std::vector<msg::SampleBatch>& batches) {
    std::string all;
    for (const msg::SampleBatch& batch : batches) all += batch.SerializeAsString();
    return all;
  };
  const std::string first = bytes(RunLockstep(config));
  EXPECT_EQ(first, bytes(RunLockstep(config)));
  config.set_seed(config.seed() + 1);
  EXPECT_NE(first, bytes(RunLockstep(config)));
}

TEST(ReplayCoreTest, RefusesAConfigWithoutTheSpaces) {
  config::RunConfig config = MakeConfig(/*capacity=*/16);
  config.mutable_env()->clear_obs_dim();
  EXPECT_THROW(ReplayCore{config}, std::invalid_argument);
}

}  // namespace
}  // namespace unthrottle::replay
