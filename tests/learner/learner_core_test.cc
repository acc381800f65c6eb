// The learner's decisions without the wire: the request window, the order batches are applied
// in, what follows each index, requests and snapshots sent again, and how a run ends (stop,
// cut, the waits for the evaluator).

#include "learner/learner_core.h"

#include <gtest/gtest.h>

#include <chrono>
#include <optional>
#include <string>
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
  EXPECT_TRUE(core.RequestsToResend(start + seconds(5), /*replay_readers=*/1).empty())
      << "a batch came 4 s ago";
  const std::vector<msg::SampleRequest> again = core.RequestsToResend(start + seconds(6), 1);
  EXPECT_EQ(Indices(again), (std::vector<uint64_t>{1, 3})) << "2 arrived and waits for 1";
  EXPECT_TRUE(again[0].repeat());
  EXPECT_TRUE(core.RequestsToResend(start + seconds(10), 1).empty()) << "asked again 4 s ago";
  EXPECT_EQ(Indices(core.RequestsToResend(start + seconds(11), 1)), (std::vector<uint64_t>{1, 3}));
  EXPECT_EQ(core.requests_resent(), 4u);
  EXPECT_EQ(core.requests_sent(), 3u + 4u);
}

TEST(LearnerCoreTest, ANewReplayReaderGetsEveryOutstandingRequestAtOnce) {
  LearnerCore core(MakeConfig(), /*repeat_requests=*/false);
  const Clock::time_point start{};
  core.Start(start);
  core.OpenWindow(start);
  EXPECT_TRUE(core.RequestsToResend(start, /*replay_readers=*/1).empty());
  ASSERT_TRUE(core.Receive(Batch(1, 11), start + milliseconds(100)));
  // The killed replay's reader is still matched (its lease runs) when the new one appears.
  const std::vector<msg::SampleRequest> again =
      core.RequestsToResend(start + milliseconds(200), /*replay_readers=*/2);
  EXPECT_EQ(Indices(again), (std::vector<uint64_t>{2, 3})) << "1 was answered";
  EXPECT_TRUE(again[0].repeat());
  EXPECT_TRUE(core.RequestsToResend(start + milliseconds(300), 2).empty()) << "asked already";
  EXPECT_TRUE(core.RequestsToResend(start + milliseconds(400), 1).empty()) << "the old one left";
  EXPECT_TRUE(core.RequestsToResend(start + milliseconds(5150), 1).empty())
      << "the silence counts from the resend, not from the last batch";
  EXPECT_EQ(Indices(core.RequestsToResend(start + seconds(6), 1)), (std::vector<uint64_t>{2, 3}));
  // Its lease ran out before the new replay came: 0, then 1.
  EXPECT_TRUE(core.RequestsToResend(start + seconds(7), 0).empty());
  EXPECT_EQ(Indices(core.RequestsToResend(start + seconds(8), 1)), (std::vector<uint64_t>{2, 3}));
}

TEST(LearnerCoreTest, AReplaySilentForLostAfterWithUpdatesToDoIsTakenForLost) {
  LearnerCore core(MakeConfig(), /*repeat_requests=*/false);
  const Clock::time_point start{};
  const Clock::duration lost_after = seconds(60);
  core.Start(start);
  core.OpenWindow(start);
  EXPECT_FALSE(core.ReplayLost(start + seconds(59), lost_after)) << "silent since the start";
  ASSERT_TRUE(core.Receive(Batch(1, 11), start + seconds(10)));
  ASSERT_TRUE(core.TakeNext());
  core.CountTrained();
  core.FinishIndex(11, start + seconds(10));
  EXPECT_FALSE(core.ReplayLost(start + seconds(69), lost_after)) << "a batch 59 s ago";
  core.HeardFromReplay(start + seconds(40));
  EXPECT_FALSE(core.ReplayLost(start + seconds(99), lost_after)) << "its stats 59 s ago";
  const std::optional<std::string> lost = core.ReplayLost(start + seconds(101), lost_after);
  ASSERT_TRUE(lost);
  EXPECT_EQ(*lost,
            "learner: the replay was silent for 61 s (no sample batch, no stats) with 1 of 30 "
            "updates done: taken for lost (its process or the network to its host is gone); the "
            "run stops");
  EXPECT_FALSE(core.ReplayLost(start + seconds(101), seconds(62))) << "a longer limit";
}

TEST(LearnerCoreTest, ARunWithNoUpdateLeftNeverTakesTheReplayForLost) {
  LearnerCore core(MakeConfig(), /*repeat_requests=*/true);
  core.Restore(/*done=*/30, /*env_steps=*/40, {});
  core.Start({});
  EXPECT_FALSE(core.ReplayLost(Clock::time_point{} + seconds(3600), seconds(60)))
      << "the final snapshot's wait needs no replay";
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
  EXPECT_FALSE(core.CutsAfterIndex()) << "not suspended";
  core.Suspend(start + seconds(10), /*by_host=*/false);
  core.Suspend(start + seconds(20), /*by_host=*/true);  // the first time counts
  EXPECT_FALSE(core.IdleLongEnoughToCut(start + milliseconds(10900), true));
  EXPECT_TRUE(core.IdleLongEnoughToCut(start + seconds(11), true));
  EXPECT_FALSE(core.IdleLongEnoughToCut(start + seconds(39), false));
  EXPECT_TRUE(core.IdleLongEnoughToCut(start + seconds(40), false));
  ASSERT_TRUE(core.Receive(Batch(1, 11), start + seconds(50)));  // a batch restarts the wait
  EXPECT_FALSE(core.IdleLongEnoughToCut(start + milliseconds(50500), true));
  EXPECT_TRUE(core.CutsAfterIndex());
}

TEST(LearnerCoreTest, AStopEndsAtACheckpointASuspendWithoutStopAtACut) {
  LearnerCore stopped(MakeConfig(), /*repeat_requests=*/false);
  stopped.Stop();
  EXPECT_TRUE(stopped.stopped());
  EXPECT_FALSE(stopped.cut_requested());
  stopped.Suspend({}, /*by_host=*/true);
  EXPECT_FALSE(stopped.cut_requested()) << "a STOP ends the run where it is";

  LearnerCore suspended(MakeConfig(), /*repeat_requests=*/false);
  EXPECT_FALSE(suspended.suspended());
  suspended.Suspend({}, /*by_host=*/false);
  EXPECT_TRUE(suspended.cut_requested());
  EXPECT_FALSE(suspended.cut());
  suspended.BeginCut({});
  EXPECT_TRUE(suspended.cut());
}

// A core with U = 30 and the evaluation snapshot at step 10 sent, not acknowledged.
LearnerCore CoreOwingOneSnapshot() {
  LearnerCore core(MakeConfig(), /*repeat_requests=*/false);
  msg::EvalSnapshot snapshot;
  snapshot.set_env_step(10);
  core.QueueSnapshot(snapshot);
  core.TakeQueuedSnapshots({});
  return core;
}

TEST(LearnerCoreTest, ACutWaitsForAMatchedEvaluatorAtMostCutAckWait) {
  const Clock::time_point start{};
  LearnerCore core = CoreOwingOneSnapshot();
  core.Suspend(start, /*by_host=*/false);
  core.BeginCut(start + seconds(1));
  EXPECT_TRUE(core.AwaitsCutAcknowledgments(start + seconds(2), /*evaluator_matched=*/true));
  EXPECT_FALSE(core.AwaitsCutAcknowledgments(start + seconds(2), /*evaluator_matched=*/false))
      << "an evaluator that went first leaves its snapshots to the checkpoint";
  EXPECT_FALSE(core.AwaitsCutAcknowledgments(start + seconds(1) + LearnerCore::kCutAckWait, true));
  msg::EvalResult result;
  result.set_env_step(10);
  core.Acknowledge(result);
  EXPECT_FALSE(core.AwaitsCutAcknowledgments(start + seconds(2), true)) << "nothing owed";
}

TEST(LearnerCoreTest, TheFinalWaitForTheEvaluatorEndsOnStopOrTheHostSignalNotOnSuspend) {
  LearnerCore core = CoreOwingOneSnapshot();
  EXPECT_FALSE(core.AwaitsFinalAcknowledgments(/*evaluator_seen=*/false)) << "none to wait for";
  EXPECT_TRUE(core.AwaitsFinalAcknowledgments(/*evaluator_seen=*/true));
  core.Suspend({}, /*by_host=*/false);
  EXPECT_TRUE(core.AwaitsFinalAcknowledgments(true)) << "Control SUSPEND: the result is near";
  core.Suspend({}, /*by_host=*/true);
  EXPECT_FALSE(core.AwaitsFinalAcknowledgments(true));

  LearnerCore stopped = CoreOwingOneSnapshot();
  stopped.Stop();
  EXPECT_FALSE(stopped.AwaitsFinalAcknowledgments(true));
}

TEST(LearnerCoreTest, CountsTrainedAndRejectedIndicesAndRejectionsInARow) {
  LearnerCore core(MakeConfig(), /*repeat_requests=*/false);
  core.Restore(/*done=*/5, /*env_steps=*/15, {});
  EXPECT_EQ(core.trained(), 5u) << "a checkpoint's indices count as trained";
  core.CountRejected();
  core.CountRejected();
  EXPECT_EQ(core.consecutive_rejections(), 2u);
  core.CountTrained();
  core.CountRejected();
  EXPECT_EQ(core.consecutive_rejections(), 1u);
  EXPECT_EQ(core.rejected(), 3u);
  EXPECT_EQ(core.trained(), 6u);
}

}  // namespace
}  // namespace unthrottle::learner
