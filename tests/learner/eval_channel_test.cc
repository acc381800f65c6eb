// The learner's side of the evaluator over DDS, against the test playing the evaluator: the
// first send waits for its reader and later ones do not, a wait given up leaves the snapshots
// queued, and the final wait ends once every snapshot is acknowledged, or at once when no
// evaluator was ever seen.

#include "learner/eval_channel.h"

#include <gtest/gtest.h>

#include <chrono>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include "proto/wire/participant.h"
#include "proto/wire/pubsub.h"
#include "proto/wire/topics.h"
#include "tests/learner/wire_test_util.h"

namespace unthrottle::learner {
namespace {

using testing::Options;
using testing::UniqueRunId;

using std::chrono::milliseconds;
using std::chrono::seconds;

// A run of 40 steps; the tests queue its snapshots themselves.
config::RunConfig MakeConfig() {
  config::RunConfig config;
  config.set_total_steps(40);
  return config;
}

// The channel on the learner's participant and the evaluator's endpoints on another.
struct Sides {
  const std::string run_id = UniqueRunId("eval-channel");
  wire::Participant learner{Options(run_id, "learner")};
  wire::Participant evaluator{Options(run_id, "evaluator")};
  LearnerCore core{MakeConfig(), /*repeat_requests=*/false};
  EvalChannel channel{learner};

  // Queues a snapshot at `env_step` in the core, as the learner does after an update.
  void Queue(uint64_t env_step, bool final) {
    msg::EvalSnapshot snapshot;
    snapshot.set_env_step(env_step);
    snapshot.set_final(final);
    core.QueueSnapshot(snapshot);
  }
};

// Waits until the channel's snapshot writer matched a reader, counting the calls.
struct ReaderWait {
  EvalChannel& channel;
  int calls = 0;
  bool operator()() {
    ++calls;
    const auto deadline = std::chrono::steady_clock::now() + seconds(10);
    while (channel.MatchedReaders() < 1 && std::chrono::steady_clock::now() < deadline)
      std::this_thread::sleep_for(milliseconds(10));
    return channel.MatchedReaders() >= 1;
  }
};

TEST(EvalChannelTest, FirstSendWaitsForTheEvaluatorsReaderAndLaterSendsDoNot) {
  Sides sides;
  wire::Subscriber<msg::EvalSnapshot> snapshots(sides.evaluator, wire::kEvalSnapshotsTopic);
  ReaderWait wait{sides.channel};
  const auto send = [&] { return sides.channel.Send(sides.core, std::ref(wait)); };

  EXPECT_TRUE(send()) << "nothing queued";
  EXPECT_EQ(wait.calls, 0);
  sides.Queue(10, /*final=*/false);
  ASSERT_TRUE(send());
  EXPECT_EQ(wait.calls, 1);
  sides.Queue(20, /*final=*/false);
  ASSERT_TRUE(send());
  EXPECT_EQ(wait.calls, 1);

  std::vector<uint64_t> steps;
  const auto deadline = std::chrono::steady_clock::now() + seconds(10);
  while (steps.size() < 2 && std::chrono::steady_clock::now() < deadline)
    if (auto snapshot = snapshots.Take(milliseconds(50)))
      steps.push_back(snapshot->message.env_step());
  EXPECT_EQ(steps, (std::vector<uint64_t>{10, 20}));
  EXPECT_FALSE(sides.core.HasQueuedSnapshots());
  EXPECT_EQ(sides.core.unacknowledged_snapshots(), 2u);
}

TEST(EvalChannelTest, SendThatGaveUpWaitingLeavesTheSnapshotsQueuedAndWaitsAgainNextTime) {
  Sides sides;
  int calls = 0;
  sides.Queue(10, /*final=*/false);
  EXPECT_FALSE(sides.channel.Send(sides.core, [&] { return ++calls, false; }));
  EXPECT_FALSE(sides.channel.Send(sides.core, [&] { return ++calls, false; }));
  EXPECT_EQ(calls, 2);
  EXPECT_TRUE(sides.core.HasQueuedSnapshots());
}

TEST(EvalChannelTest, FinalWaitEndsOnceTheEvaluatorAcknowledgedEverySnapshot) {
  Sides sides;
  wire::Subscriber<msg::EvalSnapshot> snapshots(sides.evaluator, wire::kEvalSnapshotsTopic);
  wire::Publisher<msg::EvalResult> results(sides.evaluator, wire::kEvalResultsTopic);
  ReaderWait wait{sides.channel};
  sides.Queue(40, /*final=*/true);
  ASSERT_TRUE(sides.channel.Send(sides.core, std::ref(wait)));
  ASSERT_TRUE(wire::WaitForMatched(results, 1, seconds(10)));
  sides.channel.TakeResults(sides.core, milliseconds(0));
  ASSERT_TRUE(sides.channel.evaluator_seen());

  msg::EvalResult result;
  result.set_env_step(40);
  result.set_final(true);
  int rounds = 0;
  sides.channel.AwaitFinal(sides.core, milliseconds(50), [&] {
    // The evaluator answers after the first round; the wait must not end before it.
    if (++rounds == 1) results.Publish(result);
    if (rounds >= 200) {  // 10 s: fail rather than wait for ever
      ADD_FAILURE() << "no acknowledgment taken in 10 s";
      sides.core.Stop();
    }
  });
  EXPECT_GE(rounds, 1);
  EXPECT_EQ(sides.core.unacknowledged_snapshots(), 0u);
}

TEST(EvalChannelTest, FinalWaitEndsAtOnceWhenNoEvaluatorWasEverSeen) {
  Sides sides;
  wire::Subscriber<msg::EvalSnapshot> snapshots(sides.evaluator, wire::kEvalSnapshotsTopic);
  ReaderWait wait{sides.channel};
  sides.Queue(40, /*final=*/true);
  ASSERT_TRUE(sides.channel.Send(sides.core, std::ref(wait)));
  sides.channel.TakeResults(sides.core, milliseconds(0));
  ASSERT_FALSE(sides.channel.evaluator_seen());
  int rounds = 0;
  sides.channel.AwaitFinal(sides.core, milliseconds(50), [&] { ++rounds; });
  EXPECT_EQ(rounds, 0);
  EXPECT_EQ(sides.core.unacknowledged_snapshots(), 1u);
}

}  // namespace
}  // namespace unthrottle::learner
