// Exchanges with a second process (wire_peer) over the loopback profile.

#include <gtest/gtest.h>
#include <signal.h>

#include <optional>
#include <vector>

#include "proto/wire/error.h"
#include "proto/wire/pubsub.h"
#include "proto/wire/topics.h"
#include "tests/wire/fixtures.h"
#include "tests/wire/peer_process.h"

namespace unthrottle::wire {
namespace {

using std::chrono::milliseconds;
using std::chrono::seconds;
using Clock = std::chrono::steady_clock;
using testing::Options;
using testing::PeerProcess;
using testing::UniqueRunId;

// Receives `count` toy batches from a `wire_peer send` and checks them against its report.
void ReceiveHundredThousand(bool batched) {
  constexpr uint64_t kCount = 100000;
  const std::string run = UniqueRunId(batched ? "bulk-batched" : "bulk");
  Participant participant(Options(run, "replay"));
  Subscriber<msg::TransitionBatch> subscriber(participant, kTransitionsTopic);
  std::vector<std::string> args{"send", run, std::to_string(kCount), "1"};
  if (batched) args.push_back("batched");
  PeerProcess peer(args);

  uint64_t checksum = testing::Fnv1a("");
  uint64_t received = 0;
  const auto start = Clock::now();
  while (received < kCount) {
    auto batch = subscriber.Take(seconds(10));
    ASSERT_TRUE(batch) << "stalled after " << received << " batches";
    ASSERT_EQ(batch->sequence, received + 1);
    checksum = testing::Fnv1a(batch->message.SerializeAsString(), checksum);
    ++received;
  }
  const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
  std::printf("%llu batches in %.2f s\n", static_cast<unsigned long long>(received), elapsed);

  const auto report = peer.ReadLine(seconds(30));
  ASSERT_TRUE(report);
  EXPECT_EQ(*report, "sent " + std::to_string(kCount) + " " + std::to_string(checksum));
  EXPECT_EQ(peer.Wait(seconds(10)), 0);
  EXPECT_EQ(subscriber.stats().received, kCount);
  EXPECT_EQ(subscriber.stats().gaps, 0u);
  EXPECT_EQ(subscriber.stats().rejected(), 0u);
  EXPECT_FALSE(subscriber.Take(milliseconds(100)));
}

TEST(TwoProcesses, ExchangeHundredThousandBatchesWithoutGapsOrChange) {
  ReceiveHundredThousand(/*batched=*/false);
}

TEST(TwoProcesses, ExchangeHundredThousandBatchedPublishesWithoutGapsOrChange) {
  ReceiveHundredThousand(/*batched=*/true);
}

// Sends a SampleBatch of `bytes` to a `wire_peer echo` with `profile`; true if it came back
// unchanged.
bool RoundTrip(const std::string& profile, size_t bytes) {
  const std::string run = UniqueRunId("echo-" + profile);
  Participant participant(Options(run, "learner", profile));
  Publisher<msg::SampleBatch> requests(participant, testing::kEchoRequestTopic);
  Subscriber<msg::SampleBatch> replies(participant, testing::kEchoReplyTopic);
  PeerProcess peer({"--profile", profile, "echo", run, "1"});
  EXPECT_EQ(peer.ReadLine(seconds(20)), "waiting");
  EXPECT_EQ(peer.ReadLine(seconds(20)), "ready");
  EXPECT_TRUE(WaitForMatched(requests, 1, seconds(5)));

  const msg::SampleBatch sent = testing::LargeSampleBatch(7, bytes);
  const std::string serialised = sent.SerializeAsString();
  EXPECT_GE(serialised.size(), bytes * 95 / 100);
  requests.Publish(sent);
  auto reply = replies.Take(seconds(10));
  EXPECT_EQ(peer.Wait(seconds(10)), 0);
  return reply && reply->message.SerializeAsString() == serialised;
}

TEST(TwoProcesses, RoundTripA512KBSampleBatch) { EXPECT_TRUE(RoundTrip("loopback", 512 * 1024)); }

TEST(TwoProcesses, MultihostProfileFindsPeersByUnicast) {
  EXPECT_TRUE(RoundTrip("multihost", 64 * 1024));
}

TEST(TwoProcesses, LateSubscriberGetsTheLastWeightsWithinASecond) {
  const std::string run = UniqueRunId("latest");
  Participant participant(Options(run, "actor/0"));
  PeerProcess peer({"latest", run, "5", "300000"});
  ASSERT_EQ(peer.ReadLine(seconds(20)), "published 4");

  const auto start = Clock::now();
  Subscriber<msg::PolicyWeights> subscriber(participant, kWeightsTopic);
  auto weights = subscriber.Take(seconds(1));
  const auto waited = Clock::now() - start;
  ASSERT_TRUE(weights) << "no weights within a second";
  EXPECT_EQ(weights->message.version(), 4u);
  EXPECT_EQ(weights->message.tensors(0).data_size(), 75000);
  std::printf("latest weights after %.1f ms\n",
              std::chrono::duration<double, std::milli>(waited).count());
}

TEST(TwoProcesses, PublishToAStalledReaderThrowsNamingTheTopic) {
  const std::string run = UniqueRunId("stall");
  Participant participant(Options(run, "actor/0"));
  Publisher<msg::SampleBatch> publisher(participant, testing::kStallTopic);
  PeerProcess peer({"stall", run});
  ASSERT_EQ(peer.ReadLine(seconds(20)), "ready");
  ASSERT_TRUE(WaitForMatched(publisher, 1, seconds(5)));

  const msg::SampleBatch batch = testing::LargeSampleBatch(1, 16 * 1024);
  std::string error;
  for (int i = 0; i < 10000 && error.empty(); ++i) {
    try {
      publisher.Publish(batch);
    } catch (const WireError& failure) {
      error = failure.what();
    }
  }
  EXPECT_NE(error.find("topic stall"), std::string::npos) << error;
  EXPECT_NE(error.find("could not complete within 200 ms"), std::string::npos) << error;
}

// Publishes 100 KB sample batches to a wire_peer reader on `topic`, stops the peer's process
// (SIGSTOP: its reader stays matched and never acknowledges again, as a killed process's does
// until its lease ends) and publishes `count` more. Returns the seconds those took, or nullopt
// when one failed (blocked past the topic's max_blocking).
std::optional<double> PublishPastAStoppedReader(const TopicSpec& topic, int count) {
  const std::string run = UniqueRunId("silent");
  Participant participant(Options(run, "replay"));
  Publisher<msg::SampleBatch> publisher(participant, topic);
  PeerProcess peer({"listen", run, topic.name});
  EXPECT_EQ(peer.ReadLine(seconds(20)), "ready");
  EXPECT_TRUE(WaitForMatched(publisher, 1, seconds(5)));
  const msg::SampleBatch batch = testing::LargeSampleBatch(1, 100 * 1024);
  publisher.Publish(batch);
  EXPECT_TRUE(publisher.WaitForAcknowledgments(seconds(5)));
  EXPECT_EQ(kill(peer.pid(), SIGSTOP), 0);
  const auto start = Clock::now();
  std::optional<double> took;
  try {
    for (int i = 0; i < count; ++i) publisher.Publish(batch);
    took = std::chrono::duration<double>(Clock::now() - start).count();
  } catch (const WireError& error) {
    std::printf("%s: %s\n", topic.name, error.what());
  }
  EXPECT_EQ(publisher.MatchedReaders(), 1) << "the stopped reader's lease ended during the test";
  kill(peer.pid(), SIGKILL);
  return took;
}

// What a killed actor's credit reader or a killed evaluator's snapshot reader does to its
// writer (deploy/dds/README.md "Leases and dead readers"): a kept-all writer blocks on it at
// its watermark, a kept-last one goes on.
TEST(TwoProcesses, KeptLastWriterIsNotHeldBackByAReaderThatStoppedAcknowledging) {
  const std::optional<double> took = PublishPastAStoppedReader(testing::kSilentKeepLastTopic, 40);
  ASSERT_TRUE(took) << "a kept-last writer blocked on a reader that stopped";
  std::printf("40 x 100 KB past a stopped reader in %.3f s\n", *took);
  EXPECT_LT(*took, 2.0);
}

TEST(TwoProcesses, KeptAllWriterBlocksOnAReaderThatStoppedAcknowledging) {
  EXPECT_FALSE(PublishPastAStoppedReader(testing::kSilentKeepAllTopic, 40))
      << "4 MB went past a stopped reader: the watermark that blocks a kept-all writer is gone";
}

}  // namespace
}  // namespace unthrottle::wire
