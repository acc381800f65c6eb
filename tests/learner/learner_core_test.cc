// The learner's decisions without the wire: the request window, the order batches are applied
// in, what follows each index, the snapshots awaiting the evaluator, and the cut's timing.

#include "learner/learner_core.h"

#include <gtest/gtest.h>

#include <chrono>
#include <vector>

namespace unthrottle::learner {
namespace {

using Clock = LearnerCore::Clock;
using std::chrono::milliseconds;
using std::chrono::seconds;

// T = 40, ls = 10, ups = 1: U = 30 updates; evaluation every 10 steps; prefetch 3.
config::RunConfig MakeConfig() {
  config::RunConfig config;
  config.set_total_steps(40);
  config.mutable_replay()->set_learning_starts(10);
  config.mutable_eval()->set_eval_every(10);
  config.mutable_sac()->set_batch_size(16);
  config.mutable_sac()->set_prefetch(3);
  return config;
}

msg::SampleBatch Batch(uint64_t index, uint64_t env_steps) {
  msg::SampleBatch batch;
  batch.set_request_index(index);
  batch.set_env_steps(env_steps);
  return batch;
}

std::vector<uint64_t> Indices(const std::vector<msg::SampleRequest>& requests) {
  std::vector<uint64_t> indices;
  for (const msg::SampleRequest& request : requests) indices.push_back(request.request_index());
  return indices;
}

TEST(LearnerCoreTest, OpensAWindowOfPrefetchRequestsAndMovesItOnePerIndex) {
  LearnerCore core(MakeConfig(), /*repeat_requests=*/false);
  const Clock::time_point start{};
  core.Start(start);
  const std::vector<msg::SampleRequest> first = core.OpenWindow(start);
  EXPECT_EQ(Indices(first), (std::vector<uint64_t>{1, 2, 3}));
  EXPECT_EQ(first[0].batch_size(), 16u);
  EXPECT_FALSE(first[0].repeat());
  ASSERT_TRUE(core.Receive(Batch(1, 11), start));
  ASSERT_TRUE(core.TakeNext());
  const LearnerCore::AfterIndex after = core.FinishIndex(11, start);
  ASSERT_TRUE(after.request);
  EXPECT_EQ(after.request->request_index(), 4u);
  EXPECT_EQ(core.requested_through(), 4u);
}

TEST(LearnerCoreTest, AppliesBatchesInIndexOrderWhateverTheArrivalOrder) {
  LearnerCore core(MakeConfig(), /*repeat_requests=*/false);
  core.Start({});
  core.OpenWindow({});
  ASSERT_TRUE(core.Receive(Batch(3, 13), {}));
  ASSERT_TRUE(core.Receive(Batch(2, 12), {}));
  EXPECT_FALSE(core.TakeNext()) << "index 1 has not arrived";
  ASSERT_TRUE(core.Receive(Batch(1, 11), {}));
  std::vector<uint64_t> applied;
  while (std::optional<msg::SampleBatch> batch = core.TakeNext()) {
    applied.push_back(batch->request_index());
    EXPECT_EQ(core.done(), batch->request_index());
    core.FinishIndex(batch->env_steps(), {});
  }
  EXPECT_EQ(applied, (std::vector<uint64_t>{1, 2, 3}));
}

TEST(LearnerCoreTest, RefusesBatchesDoneNotRequestedOrAlreadyWaiting) {
  LearnerCore core(MakeConfig(), /*repeat_requests=*/false);
  core.Start({});
  core.OpenWindow({});
  ASSERT_TRUE(core.Receive(Batch(1, 11), {}));
  ASSERT_TRUE(core.TakeNext());
  core.FinishIndex(11, {});
  EXPECT_FALSE(core.Receive(Batch(1, 11), {}));  // done
  EXPECT_FALSE(core.Receive(Batch(9, 19), {}));  // never requested
  ASSERT_TRUE(core.Receive(Batch(3, 13), {}));
  EXPECT_FALSE(core.Receive(Batch(3, 13), {}));  // waiting already
  EXPECT_EQ(core.unexpected_batches(), 3u);
  EXPECT_EQ(core.pending_batches(), 1u);
}

// Every step up to learning_starts is collected before update 1, so the evaluations
// scheduled there are of the initial weights, queued at the start, not after update 1.
TEST(LearnerCoreTest, EvaluationsUpToLearningStartsAreOfTheInitialWeights) {
  config::RunConfig config = MakeConfig();  // T = 40, ls = 10
  config.mutable_eval()->set_eval_every(5);
  config.mutable_eval()->set_eval_at_start(true);
  LearnerCore core(config, /*repeat_requests=*/false);
  core.Start({});
  EXPECT_EQ(core.InitialEvaluations(), (std::vector<uint64_t>{0, 5, 10}));
  core.OpenWindow({});
  std::vector<uint64_t> after_updates;
  for (uint64_t k = 1; k <= 30; ++k) {
    ASSERT_TRUE(core.Receive(Batch(k, 10 + k), {}));
    ASSERT_TRUE(core.TakeNext());
    const LearnerCore::AfterIndex after = core.FinishIndex(10 + k, {});
    if (k == 5) EXPECT_EQ(after.evaluations, (std::vector<uint64_t>{15})) << "step 15, update 5";
    after_updates.insert(after_updates.end(), after.evaluations.begin(), after.evaluations.end());
  }
  EXPECT_EQ(after_updates, (std::vector<uint64_t>{15, 20, 25, 30, 35}));

  config.mutable_eval()->set_eval_at_start(false);
  config.mutable_replay()->set_learning_starts(0);
  LearnerCore no_warm_up(config, /*repeat_requests=*/false);
  EXPECT_TRUE(no_warm_up.InitialEvaluations().empty());
}

TEST(LearnerCoreTest, EachIndexOwesTheEvaluationsItsBatchPassedAndWeightsEveryN) {
  config::RunConfig config = MakeConfig();
  config.mutable_sac()->set_weights_every(4);
  config.mutable_sac()->set_checkpoint_every(5);
  LearnerCore core(config, /*repeat_requests=*/false);
  core.Start({});
  core.OpenWindow({});
  std::vector<uint64_t> evaluations, weights, checkpoints;
  for (uint64_t k = 1; k <= 30; ++k) {
    ASSERT_TRUE(core.Receive(Batch(k, 10 + k), {}));
    ASSERT_TRUE(core.TakeNext());
    const LearnerCore::AfterIndex after = core.FinishIndex(10 + k, {});
    evaluations.insert(evaluations.end(), after.evaluations.begin(), after.evaluations.end());
    if (after.weights) weights.push_back(k);
    if (after.checkpoint) checkpoints.push_back(k);
    EXPECT_EQ(after.request.has_value(), k + 3 <= 30) << k;
  }
  // Env steps 11..40; the final evaluation stands for 40.
  EXPECT_EQ(evaluations, (std::vector<uint64_t>{10, 20, 30}));
  EXPECT_EQ(weights, (std::vector<uint64_t>{4, 8, 12, 16, 20, 24, 28, 30}));
  EXPECT_EQ(checkpoints, (std::vector<uint64_t>{5, 10, 15, 20, 25, 30}));
  EXPECT_TRUE(core.finished());
  EXPECT_FALSE(core.CutsAfterIndex()) << "after the last index the run completes, not cuts";
}

TEST(LearnerCoreTest, ARestoredCoreContinuesItsIndicesAndScheduleAndMarksRequestsRepeat) {
  LearnerCore core(MakeConfig(), /*repeat_requests=*/true);
  msg::EvalSnapshot left;
  left.set_env_step(20);
  core.Restore(/*done=*/12, /*env_steps=*/22, {left});
  core.Start({});
  const std::vector<msg::SampleRequest> first = core.OpenWindow({});
  EXPECT_EQ(Indices(first), (std::vector<uint64_t>{13, 14, 15}));
  EXPECT_TRUE(first[0].repeat());
  EXPECT_EQ(core.unacknowledged_snapshots(), 1u);
  EXPECT_TRUE(core.HasQueuedSnapshots()) << "a restored snapshot goes out again";
  ASSERT_TRUE(core.Receive(Batch(13, 23), {}));
  ASSERT_TRUE(core.TakeNext());
  EXPECT_TRUE(core.FinishIndex(23, {}).evaluations.empty()) << "20 was owed before the cut";
  EXPECT_THROW(LearnerCore(MakeConfig(), true).Restore(31, 41, {}), std::invalid_argument);
}

TEST(LearnerCoreTest, OutstandingRequestsAreAskedAgainAfterSilenceMarkedRepeat) {
  LearnerCore core(MakeConfig(), /*repeat_requests=*/false);
  const Clock::time_point start{};
  core.Start(start);
  core.OpenWindow(start);
  ASSERT_TRUE(core.Receive(Batch(2, 12), start + seconds(1)));
  EXPECT_TRUE(core.RequestsToResend(start + seconds(5)).empty()) << "a batch came 4 s ago";
  const std::vector<msg::SampleRequest> again = core.RequestsToResend(start + seconds(6));
  EXPECT_EQ(Indices(again), (std::vector<uint64_t>{1, 3})) << "2 arrived and waits for 1";
  EXPECT_TRUE(again[0].repeat());
  EXPECT_TRUE(core.RequestsToResend(start + seconds(10)).empty()) << "asked again 4 s ago";
  EXPECT_EQ(Indices(core.RequestsToResend(start + seconds(11))), (std::vector<uint64_t>{1, 3}));
}

TEST(LearnerCoreTest, SnapshotsGoOutOnceThenAgainEveryResendUntilAcknowledged) {
  LearnerCore core(MakeConfig(), /*repeat_requests=*/false);
  const Clock::time_point start{};
  for (uint64_t step : {10, 20}) {
    msg::EvalSnapshot snapshot;
    snapshot.set_env_step(step);
    core.QueueSnapshot(snapshot);
  }
  EXPECT_EQ(core.TakeQueuedSnapshots(start).size(), 2u);
  EXPECT_FALSE(core.HasQueuedSnapshots());
  EXPECT_TRUE(core.TakeSnapshotsToResend(start + seconds(4)).empty());
  msg::EvalResult result;
  result.set_env_step(10);
  core.Acknowledge(result);
  const std::vector<const msg::EvalSnapshot*> again =
      core.TakeSnapshotsToResend(start + seconds(5));
  ASSERT_EQ(again.size(), 1u);
  EXPECT_EQ(again[0]->env_step(), 20u);
  EXPECT_EQ(core.UnacknowledgedSnapshots().size(), 1u);
  result.set_env_step(20);
  result.set_final(true);  // another snapshot: (20, final) was never sent
  core.Acknowledge(result);
  EXPECT_EQ(core.unacknowledged_snapshots(), 1u);
}

TEST(LearnerCoreTest, ASuspendedCoreCutsAfterIdleShortOnceTheReplayIsGoneElseLong) {
  LearnerCore core(MakeConfig(), /*repeat_requests=*/false);
  const Clock::time_point start{};
  core.Start(start);
  core.OpenWindow(start);
  EXPECT_FALSE(core.IdleLongEnoughToCut(start + seconds(100), /*replay_reader_gone=*/true))
      << "not suspended";
  core.MarkSuspended(start + seconds(10));
  core.MarkSuspended(start + seconds(20));  // the first time counts
  EXPECT_FALSE(core.IdleLongEnoughToCut(start + milliseconds(10900), true));
  EXPECT_TRUE(core.IdleLongEnoughToCut(start + seconds(11), true));
  EXPECT_FALSE(core.IdleLongEnoughToCut(start + seconds(39), false));
  EXPECT_TRUE(core.IdleLongEnoughToCut(start + seconds(40), false));
  ASSERT_TRUE(core.Receive(Batch(1, 11), start + seconds(50)));  // a batch restarts the wait
  EXPECT_FALSE(core.IdleLongEnoughToCut(start + milliseconds(50500), true));
  EXPECT_TRUE(core.CutsAfterIndex());
}

}  // namespace
}  // namespace unthrottle::learner
