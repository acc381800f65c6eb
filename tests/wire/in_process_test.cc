// The in-process transport (in_process_bus.h) behind the same Publisher, Subscriber and WaitSet:
// what the roles rely on from DDS holds on it too.

#include <gtest/gtest.h>

#include <map>
#include <string>
#include <thread>
#include <vector>

#include "proto/wire/error.h"
#include "proto/wire/hop_times.h"
#include "proto/wire/pubsub.h"
#include "proto/wire/topics.h"
#include "proto/wire/waitset.h"
#include "tests/wire/fixtures.h"

namespace unthrottle::wire {
namespace {

using std::chrono::milliseconds;
using std::chrono::seconds;
using Clock = std::chrono::steady_clock;
using testing::UniqueRunId;

// Topics of this test's own (hop times are counted per topic name, process-wide).
constexpr TopicSpec kOrdered{"in_process_ordered", TopicKind::kData};
constexpr TopicSpec kSmall{"in_process_small", TopicKind::kData, /*max_samples=*/4,
                           /*max_blocking=*/milliseconds(200)};
// As kSmall, but a writer waits long enough for a reader that a loaded machine starts late.
constexpr TopicSpec kSmallPatient{"in_process_small_patient", TopicKind::kData,
                                  /*max_samples=*/4, /*max_blocking=*/seconds(5)};
constexpr TopicSpec kSmallKeepLast{"in_process_small_keep_last", TopicKind::kData,
                                   /*max_samples=*/4, /*max_blocking=*/milliseconds(200),
                                   /*writer_depth=*/1};
constexpr TopicSpec kLatest{"in_process_latest", TopicKind::kLatestState};

ParticipantOptions InProcessOptions(const std::string& run, const std::string& sender) {
  ParticipantOptions options = testing::Options(run, sender);
  for (const TopicSpec& topic : {kOrdered, kSmall, kSmallPatient, kSmallKeepLast, kLatest})
    options.in_process_topics.push_back(topic.name);
  return options;
}

msg::Credit CreditFor(uint64_t steps) {
  msg::Credit credit;
  credit.set_max_actor_steps(steps);
  return credit;
}

class InProcess : public ::testing::Test {
 protected:
  const std::string run_ = UniqueRunId("inproc");
  Participant sender_{InProcessOptions(run_, "sender")};
  Participant receiver_{InProcessOptions(run_, "receiver")};
};

TEST_F(InProcess, DeliversEachWritersMessagesInOrderWithSenderAndSequence) {
  Participant other(InProcessOptions(run_, "other"));
  Subscriber<msg::Credit> subscriber(receiver_, kOrdered);
  Publisher<msg::Credit> first(sender_, kOrdered);
  Publisher<msg::Credit> second(other, kOrdered);
  for (uint64_t i = 1; i <= 100; ++i) {
    first.Publish(CreditFor(i));
    second.Publish(CreditFor(1000 + i));
  }
  std::map<std::string, uint64_t> next = {{"sender", 1}, {"other", 1}};
  for (int i = 0; i < 200; ++i) {
    auto received = subscriber.Take(seconds(5));
    ASSERT_TRUE(received) << "message " << i;
    uint64_t& expected = next[received->sender];
    EXPECT_EQ(received->sequence, expected);
    EXPECT_EQ(received->message.max_actor_steps(),
              (received->sender == "other" ? 1000 : 0) + expected);
    ++expected;
  }
  EXPECT_FALSE(subscriber.Poll());
  EXPECT_EQ(subscriber.stats().received, 200u);
  EXPECT_EQ(subscriber.stats().gaps + subscriber.stats().rejected(), 0u);
  const std::vector<WriterRecord> writers = subscriber.Writers();
  ASSERT_EQ(writers.size(), 2u);
  for (const WriterRecord& writer : writers) EXPECT_EQ(writer.last_sequence, 100u);
}

TEST_F(InProcess, MatchedCountsFollowEndpointsAsTheyComeAndGo) {
  Publisher<msg::Credit> publisher(sender_, kOrdered);
  EXPECT_EQ(publisher.MatchedReaders(), 0);
  EXPECT_FALSE(WaitForMatched(publisher, 1, milliseconds(20)));
  {
    Subscriber<msg::Credit> one(receiver_, kOrdered);
    Subscriber<msg::Credit> observer(receiver_, kOrdered, ReaderKind::kObserver);
    // No discovery in between: matched from construction on.
    EXPECT_EQ(publisher.MatchedReaders(), 2);
    EXPECT_EQ(one.MatchedWriters(), 1);
    EXPECT_TRUE(WaitForMatched(one, 1, milliseconds(0)));
  }
  EXPECT_EQ(publisher.MatchedReaders(), 0);
  Subscriber<msg::Credit> late(receiver_, kOrdered);
  {
    Publisher<msg::Credit> another(receiver_, kOrdered);
    EXPECT_EQ(late.MatchedWriters(), 2);
  }
  EXPECT_EQ(late.MatchedWriters(), 1);
}

TEST_F(InProcess, MeetsOnlyEndpointsOfTheSameRunThatCarryTheTopicInProcess) {
  Participant other_run(InProcessOptions(UniqueRunId("inproc-other"), "stranger"));
  Participant on_dds(testing::Options(run_, "dds-reader"));
  Subscriber<msg::Credit> foreign(other_run, kOrdered);
  Subscriber<msg::Credit> dds(on_dds, kOrdered);
  Publisher<msg::Credit> publisher(sender_, kOrdered);
  publisher.Publish(CreditFor(1));
  EXPECT_EQ(publisher.MatchedReaders(), 0);
  EXPECT_FALSE(foreign.Take(milliseconds(50)));
  EXPECT_FALSE(dds.Take(milliseconds(50)));
}

TEST_F(InProcess, VolatileReaderMissesWhatWasWrittenBeforeItMatched) {
  Publisher<msg::Credit> publisher(sender_, kOrdered);
  publisher.Publish(CreditFor(1));
  Subscriber<msg::Credit> subscriber(receiver_, kOrdered);
  publisher.Publish(CreditFor(2));
  auto received = subscriber.Take(seconds(1));
  ASSERT_TRUE(received);
  EXPECT_EQ(received->message.max_actor_steps(), 2u);
  EXPECT_EQ(subscriber.stats().gaps, 0u) << "a late reader starts wherever the writer is";
}

TEST_F(InProcess, KeepAllWriterBlocksOnAFullReaderThenFailsNamingTheTopic) {
  Subscriber<msg::Credit> silent(receiver_, kSmall);
  Publisher<msg::Credit> publisher(sender_, kSmall);
  for (uint64_t i = 1; i <= 4; ++i) publisher.Publish(CreditFor(i));
  const auto started = Clock::now();
  try {
    publisher.Publish(CreditFor(5));
    FAIL() << "a fifth message fitted into a reader of four";
  } catch (const WireError& error) {
    EXPECT_NE(std::string(error.what()).find(kSmall.name), std::string::npos) << error.what();
  }
  EXPECT_GE(Clock::now() - started, kSmall.max_blocking);
  EXPECT_EQ(publisher.Statistics().throttle_count, 1u);
  EXPECT_EQ(publisher.published(), 5u) << "a failed write uses up its sequence number";
}

TEST_F(InProcess, BlockedWriterGoesOnAsSoonAsItsReaderTakes) {
  Subscriber<msg::Credit> subscriber(receiver_, kSmallPatient);
  Publisher<msg::Credit> publisher(sender_, kSmallPatient);
  for (uint64_t i = 1; i <= 4; ++i) publisher.Publish(CreditFor(i));
  std::thread taker([&] {
    std::this_thread::sleep_for(milliseconds(50));
    EXPECT_TRUE(subscriber.Take(seconds(1)));
  });
  const auto started = Clock::now();
  try {
    publisher.Publish(CreditFor(5));
  } catch (const WireError& error) {
    taker.join();
    FAIL() << error.what();
  }
  const auto blocked = Clock::now() - started;
  taker.join();
  EXPECT_LT(blocked, seconds(4)) << "went on when the reader took, not at the blocking time";
  EXPECT_EQ(publisher.Statistics().throttle_count, 1u);
  for (uint64_t i = 2; i <= 5; ++i) {
    auto received = subscriber.Take(seconds(1));
    ASSERT_TRUE(received);
    EXPECT_EQ(received->message.max_actor_steps(), i);
  }
  EXPECT_EQ(subscriber.stats().gaps, 0u);
}

TEST_F(InProcess, FullReaderHoldsBackAKeepLastWriterTooAsLocalDeliveryDoes) {
  Subscriber<msg::Credit> silent(receiver_, kSmallKeepLast);
  Publisher<msg::Credit> publisher(sender_, kSmallKeepLast);
  for (uint64_t i = 1; i <= 4; ++i) publisher.Publish(CreditFor(i));
  EXPECT_THROW(publisher.Publish(CreditFor(5)), WireError);
  EXPECT_EQ(publisher.Statistics().throttle_count, 1u);
  for (uint64_t i = 1; i <= 4; ++i) {
    auto received = silent.Take(seconds(1));
    ASSERT_TRUE(received);
    EXPECT_EQ(received->message.max_actor_steps(), i) << "nothing older was dropped";
  }
}

TEST_F(InProcess, ObserverNeverHoldsAWriterBackAndCountsWhatItMissed) {
  Subscriber<msg::Credit> observer(receiver_, kSmall, ReaderKind::kObserver);
  Publisher<msg::Credit> publisher(sender_, kSmall);
  publisher.Publish(CreditFor(1));
  ASSERT_TRUE(observer.Take(seconds(1)));
  const int written = kObserverDepth + 44;
  for (int i = 1; i <= written; ++i) publisher.Publish(CreditFor(1 + i));
  int taken = 0;
  while (observer.Poll()) ++taken;
  EXPECT_EQ(taken, kObserverDepth);
  EXPECT_EQ(observer.stats().gaps, 44u);
  EXPECT_EQ(publisher.Statistics().throttle_count, 0u);
}

TEST_F(InProcess, LatestStateReaderTakesTheNewestAndCountsTheRestAsSuperseded) {
  Subscriber<msg::PolicyWeights> subscriber(receiver_, kLatest);
  Publisher<msg::PolicyWeights> publisher(sender_, kLatest);
  publisher.Publish(testing::Weights(1, 100));
  ASSERT_TRUE(subscriber.Take(seconds(1)));
  for (uint64_t version = 2; version <= 6; ++version)
    publisher.Publish(testing::Weights(version, 100));
  auto received = subscriber.Take(seconds(1));
  ASSERT_TRUE(received);
  EXPECT_EQ(received->message.version(), 6u);
  EXPECT_FALSE(subscriber.Poll());
  EXPECT_EQ(subscriber.stats().superseded, 4u);
  EXPECT_EQ(subscriber.stats().gaps, 0u);
}

TEST_F(InProcess, LateLatestStateReaderGetsTheNewestOfEachLiveWriter) {
  {
    Publisher<msg::PolicyWeights> publisher(sender_, kLatest);
    for (uint64_t version = 1; version <= 3; ++version)
      publisher.Publish(testing::Weights(version, 100));
    Subscriber<msg::PolicyWeights> late(receiver_, kLatest);
    auto received = late.Take(seconds(1));
    ASSERT_TRUE(received);
    EXPECT_EQ(received->message.version(), 3u);
    EXPECT_EQ(received->sequence, 3u);
  }
  // Transient-local, not transient: the kept sample went with its writer.
  Subscriber<msg::PolicyWeights> later(receiver_, kLatest);
  EXPECT_FALSE(later.Take(milliseconds(50)));
}

TEST_F(InProcess, WrittenMessagesAreAcknowledgedAtOnceAndOutliveTheirWriter) {
  Subscriber<msg::Credit> subscriber(receiver_, kOrdered);
  {
    Publisher<msg::Credit> publisher(sender_, kOrdered);
    for (uint64_t i = 1; i <= 3; ++i) publisher.Publish(CreditFor(i));
    EXPECT_TRUE(publisher.WaitForAcknowledgments(milliseconds(0)));
  }
  EXPECT_EQ(subscriber.MatchedWriters(), 0);
  for (uint64_t i = 1; i <= 3; ++i) {
    auto received = subscriber.Take(seconds(1));
    ASSERT_TRUE(received);
    EXPECT_EQ(received->message.max_actor_steps(), i);
  }
}

TEST_F(InProcess, RejectsAndCountsWrongTypesAndPayloadsThatDoNotParse) {
  Subscriber<msg::Credit> subscriber(receiver_, kOrdered);
  RawWriter writer(sender_, kOrdered);
  writer.Write(MessageTypeIdOf<msg::TransitionBatch>(),
               testing::ToyBatch(1, 2).SerializeAsString());
  // A varint of eleven continuation bytes: no protobuf parser accepts it.
  writer.Write(MessageTypeIdOf<msg::Credit>(), std::string(11, '\xff'));
  writer.Write(MessageTypeIdOf<msg::Credit>(), CreditFor(7).SerializeAsString());
  auto received = subscriber.Take(seconds(1));
  ASSERT_TRUE(received);
  EXPECT_EQ(received->message.max_actor_steps(), 7u);
  EXPECT_EQ(received->sequence, 3u);
  EXPECT_EQ(subscriber.stats().wrong_type, 1u);
  EXPECT_EQ(subscriber.stats().malformed, 1u);
  EXPECT_EQ(subscriber.stats().received, 1u);
  EXPECT_EQ(subscriber.stats().gaps, 0u) << "a rejected envelope is not a lost one";
}

TEST_F(InProcess, OneWaitSetWakesOnInProcessAndDdsReadersAlike) {
  Participant dds_sender(testing::Options(run_, "dds-sender"));
  Subscriber<msg::Credit> in_process(receiver_, kOrdered);
  Subscriber<msg::Stats> on_dds(receiver_, kStatsTopic);
  WaitSet waitset(receiver_);
  ASSERT_EQ(waitset.Attach(in_process), 0u);
  ASSERT_EQ(waitset.Attach(on_dds), 1u);
  Publisher<msg::Credit> credit(sender_, kOrdered);
  Publisher<msg::Stats> stats(dds_sender, kStatsTopic);
  ASSERT_TRUE(WaitForMatched(stats, 1, seconds(5)));
  EXPECT_TRUE(waitset.Wait(milliseconds(20)).empty());

  // A wait already under way wakes when the in-process message comes.
  std::thread writer([&] {
    std::this_thread::sleep_for(milliseconds(30));
    credit.Publish(CreditFor(1));
  });
  EXPECT_EQ(waitset.Wait(seconds(5)), std::vector<size_t>{0});
  writer.join();
  ASSERT_TRUE(in_process.Poll());
  EXPECT_TRUE(waitset.Wait(milliseconds(20)).empty()) << "still triggered after its take";

  stats.Publish(msg::Stats());
  EXPECT_EQ(waitset.Wait(seconds(5)), std::vector<size_t>{1});
  credit.Publish(CreditFor(2));
  const auto deadline = Clock::now() + seconds(5);
  std::vector<size_t> ready;
  while (ready.size() < 2 && Clock::now() < deadline) ready = waitset.Wait(seconds(1));
  EXPECT_EQ(ready, (std::vector<size_t>{0, 1}));
}

TEST_F(InProcess, HopTimesCountTheInProcessPath) {
  Subscriber<msg::Credit> subscriber(receiver_, kOrdered);
  Publisher<msg::Credit> publisher(sender_, kOrdered);
  ResetHopTimes();
  for (uint64_t i = 1; i <= 20; ++i) publisher.Publish(CreditFor(i));
  for (int i = 0; i < 20; ++i) ASSERT_TRUE(subscriber.Take(seconds(1)));
  const HopTimes times = ReadHopTimes().at(kOrdered.name);
  EXPECT_EQ(times.written, 20u);
  EXPECT_EQ(times.taken, 20u);
  EXPECT_GT(times.write_ns, 0u);
  EXPECT_GT(times.transit_ns, 0u);
}

TEST(InProcessTopics, LeaveWhatTheMonitorWatchesOnDds) {
  for (const TopicSpec& watched : {kStatsTopic, kEpisodesTopic, kEvalResultsTopic, kControlTopic})
    for (const TopicSpec& topic : kInProcessTopics) EXPECT_STRNE(topic.name, watched.name);
}

}  // namespace
}  // namespace unthrottle::wire
