// The wire layer's observer readers, as the monitor uses them: they match every writer, take
// what arrives, and never hold a writer back the way a reliable member reader does.

#include <gtest/gtest.h>

#include "proto/wire/error.h"
#include "proto/wire/pubsub.h"
#include "proto/wire/qos.h"
#include "tests/wire/fixtures.h"

namespace unthrottle::wire {
namespace {

using std::chrono::milliseconds;
using std::chrono::seconds;

// A reader that holds two samples makes a reliable writer wait 200 ms, then fail.
constexpr TopicSpec kSmall{"monitor_observer_small", TopicKind::kData, /*max_samples=*/2,
                           /*max_blocking=*/milliseconds(200)};

msg::Stats Numbered(double n) {
  msg::Stats stats;
  (*stats.mutable_values())["n"] = n;
  return stats;
}

class ObserverReader : public ::testing::Test {
 protected:
  const std::string run_ = testing::UniqueRunId("observer");
  Participant role_{testing::Options(run_, "replay")};
  Participant monitor_{testing::Options(run_, "monitor")};
};

TEST_F(ObserverReader, IsBestEffortVolatileKeepLast) {
  Subscriber<msg::Stats> observer(monitor_, kStatsTopic, ReaderKind::kObserver);
  Qos qos(dds_create_qos());
  ASSERT_EQ(dds_get_qos(observer.reader(), qos.get()), DDS_RETCODE_OK);
  dds_reliability_kind_t reliability;
  dds_duration_t blocking;
  ASSERT_TRUE(dds_qget_reliability(qos.get(), &reliability, &blocking));
  EXPECT_EQ(reliability, DDS_RELIABILITY_BEST_EFFORT);
  dds_durability_kind_t durability;
  ASSERT_TRUE(dds_qget_durability(qos.get(), &durability));
  EXPECT_EQ(durability, DDS_DURABILITY_VOLATILE);
  dds_history_kind_t history;
  int32_t depth;
  ASSERT_TRUE(dds_qget_history(qos.get(), &history, &depth));
  EXPECT_EQ(history, DDS_HISTORY_KEEP_LAST);
  EXPECT_EQ(depth, kObserverDepth);
}

TEST_F(ObserverReader, NeverHoldsBackAWriterAndCountsWhatItDropped) {
  Subscriber<msg::Stats> observer(monitor_, kSmall, ReaderKind::kObserver);
  Publisher<msg::Stats> publisher(role_, kSmall);
  ASSERT_TRUE(WaitForMatched(publisher, 1, seconds(5)));
  publisher.Publish(Numbered(1));
  ASSERT_TRUE(observer.Take(seconds(1)));
  // Far more than the topic's two samples, never taken meanwhile: no publish waits or fails.
  const int burst = 2 * kObserverDepth;
  for (int n = 2; n <= burst + 1; ++n) ASSERT_NO_THROW(publisher.Publish(Numbered(n)));
  int taken = 0;
  double last = 0;
  while (auto received = observer.Take(milliseconds(100))) {
    ++taken;
    last = received->message.values().at("n");
  }
  EXPECT_EQ(taken, kObserverDepth);  // the newest ones
  EXPECT_EQ(last, burst + 1);
  EXPECT_EQ(observer.stats().gaps, static_cast<uint64_t>(burst - kObserverDepth));
}

TEST_F(ObserverReader, MemberReaderOfTheSameTopicHoldsTheWriterBack) {
  Subscriber<msg::Stats> member(monitor_, kSmall);
  Publisher<msg::Stats> publisher(role_, kSmall);
  ASSERT_TRUE(WaitForMatched(publisher, 1, seconds(5)));
  publisher.Publish(Numbered(1));
  publisher.Publish(Numbered(2));
  EXPECT_THROW(publisher.Publish(Numbered(3)), WireError);
}

TEST_F(ObserverReader, MatchesLatestStateWritersAndGetsWhatTheyPublishNext) {
  Publisher<msg::PolicyWeights> publisher(role_, kWeightsTopic);
  Subscriber<msg::PolicyWeights> observer(monitor_, kWeightsTopic, ReaderKind::kObserver);
  ASSERT_TRUE(WaitForMatched(publisher, 1, seconds(5)));
  msg::PolicyWeights weights;
  weights.set_version(3);
  publisher.Publish(weights);
  const auto received = observer.Take(seconds(2));
  ASSERT_TRUE(received);
  EXPECT_EQ(received->message.version(), 3u);
}

}  // namespace
}  // namespace unthrottle::wire
