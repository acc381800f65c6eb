#include "proto/wire/pubsub.h"

#include <gtest/gtest.h>

#include "proto/wire/error.h"
#include "proto/wire/qos.h"
#include "proto/wire/topics.h"
#include "proto/wire/waitset.h"
#include "tests/wire/fixtures.h"

namespace unthrottle::wire {
namespace {

using std::chrono::milliseconds;
using std::chrono::seconds;
using Clock = std::chrono::steady_clock;
using testing::Options;
using testing::UniqueRunId;

class PubSub : public ::testing::Test {
 protected:
  const std::string run_ = UniqueRunId("pubsub");
  Participant sender_{Options(run_, "sender")};
  Participant receiver_{Options(run_, "receiver")};
};

msg::Credit CreditFor(uint64_t steps) {
  msg::Credit credit;
  credit.set_actor_id(3);
  credit.set_max_actor_steps(steps);
  return credit;
}

TEST_F(PubSub, DeliversInOrderWithSenderAndConsecutiveSequenceNumbers) {
  Subscriber<msg::Credit> subscriber(receiver_, kCreditTopic);
  Publisher<msg::Credit> publisher(sender_, kCreditTopic);
  ASSERT_TRUE(WaitForMatched(publisher, 1, seconds(5)));
  for (uint64_t i = 1; i <= 100; ++i) publisher.Publish(CreditFor(i));
  EXPECT_EQ(publisher.published(), 100u);
  for (uint64_t i = 1; i <= 100; ++i) {
    auto received = subscriber.Take(seconds(5));
    ASSERT_TRUE(received) << "message " << i;
    EXPECT_EQ(received->message.max_actor_steps(), i);
    EXPECT_EQ(received->sequence, i);
    EXPECT_EQ(received->sender, "sender");
  }
  EXPECT_FALSE(subscriber.Poll());
  EXPECT_EQ(subscriber.stats().received, 100u);
  EXPECT_EQ(subscriber.stats().gaps, 0u);
  EXPECT_EQ(subscriber.stats().rejected(), 0u);
  ASSERT_EQ(subscriber.Writers().size(), 1u);
  EXPECT_EQ(subscriber.Writers()[0].sender, "sender");
  EXPECT_EQ(subscriber.Writers()[0].last_sequence, 100u);
}

TEST_F(PubSub, TakeIntoRefillsTheCallersMessage) {
  Subscriber<msg::Credit> subscriber(receiver_, kCreditTopic);
  Publisher<msg::Credit> publisher(sender_, kCreditTopic);
  ASSERT_TRUE(WaitForMatched(publisher, 1, seconds(5)));
  publisher.Publish(CreditFor(7));
  msg::Credit exhausted = CreditFor(8);
  exhausted.set_budget_exhausted(true);
  publisher.Publish(exhausted);
  Received<msg::Credit> received;
  ASSERT_TRUE(subscriber.TakeInto(received, seconds(1)));
  EXPECT_EQ(received.message.max_actor_steps(), 7u);
  EXPECT_FALSE(received.message.budget_exhausted());
  ASSERT_TRUE(subscriber.TakeInto(received, seconds(1)));
  EXPECT_EQ(received.message.max_actor_steps(), 8u);
  EXPECT_TRUE(received.message.budget_exhausted());
  EXPECT_EQ(received.sequence, 2u);
  EXPECT_FALSE(subscriber.TakeInto(received, milliseconds(10)));
}

TEST_F(PubSub, TakeWaitsAtMostItsTimeout) {
  Subscriber<msg::Credit> subscriber(receiver_, kCreditTopic);
  const auto start = Clock::now();
  EXPECT_FALSE(subscriber.Take(milliseconds(100)));
  const auto waited = Clock::now() - start;
  EXPECT_GE(waited, milliseconds(95));
  EXPECT_LT(waited, milliseconds(1000));
}

TEST_F(PubSub, WaitForMatchedTimesOutWithoutPeers) {
  Publisher<msg::Credit> publisher(sender_, kCreditTopic);
  const auto start = Clock::now();
  EXPECT_FALSE(WaitForMatched(publisher, 1, milliseconds(100)));
  EXPECT_GE(Clock::now() - start, milliseconds(100));
  Subscriber<msg::Credit> subscriber(receiver_, kCreditTopic);
  EXPECT_TRUE(WaitForMatched(publisher, 1, seconds(5)));
  EXPECT_TRUE(WaitForMatched(subscriber, 1, seconds(5)));
  EXPECT_FALSE(WaitForMatched(subscriber, 2, milliseconds(50)));
}

TEST_F(PubSub, LateSubscriberGetsTheLatestWeightsWithinASecond) {
  Publisher<msg::PolicyWeights> publisher(sender_, kWeightsTopic);
  for (uint64_t version = 0; version < 5; ++version)
    publisher.Publish(testing::Weights(version, 1000));
  Subscriber<msg::PolicyWeights> late(receiver_, kWeightsTopic);
  auto weights = late.Take(seconds(1));
  ASSERT_TRUE(weights);
  EXPECT_EQ(weights->message.version(), 4u);
  EXPECT_FALSE(late.Poll()) << "keep-last 1 holds only the latest";
}

TEST_F(PubSub, LatestStateCountsReplacedSamplesAsSupersededNotAsGaps) {
  Subscriber<msg::PolicyWeights> subscriber(receiver_, kWeightsTopic);
  Publisher<msg::PolicyWeights> publisher(sender_, kWeightsTopic);
  ASSERT_TRUE(WaitForMatched(publisher, 1, seconds(5)));
  publisher.Publish(testing::Weights(0, 100));
  ASSERT_TRUE(subscriber.Take(seconds(1)));
  for (uint64_t version = 1; version <= 9; ++version)
    publisher.Publish(testing::Weights(version, 100));
  auto latest = subscriber.Take(seconds(1));
  ASSERT_TRUE(latest);
  EXPECT_EQ(latest->message.version(), 9u);
  EXPECT_EQ(subscriber.stats().superseded, 8u);
  EXPECT_EQ(subscriber.stats().gaps, 0u);
}

TEST_F(PubSub, PublishThatCannotCompleteThrowsNamingTheTopic) {
  constexpr TopicSpec kStuck{"stuck_in_process", TopicKind::kData, /*max_samples=*/2,
                             /*max_blocking=*/milliseconds(200)};
  Subscriber<msg::Credit> never_takes(receiver_, kStuck);
  Publisher<msg::Credit> publisher(sender_, kStuck);
  ASSERT_TRUE(WaitForMatched(publisher, 1, seconds(5)));
  publisher.Publish(CreditFor(1));
  publisher.Publish(CreditFor(2));
  const auto start = Clock::now();
  try {
    publisher.Publish(CreditFor(3));
    ADD_FAILURE() << "a publish into a full reader returned";
  } catch (const WireError& error) {
    EXPECT_NE(std::string(error.what()).find("topic stuck_in_process"), std::string::npos)
        << error.what();
  }
  EXPECT_GE(Clock::now() - start, milliseconds(190));
  // The reader catches up: what it held arrives, then the failure shows as a gap.
  ASSERT_TRUE(never_takes.Take(seconds(1)));
  ASSERT_TRUE(never_takes.Take(seconds(1)));
  publisher.Publish(CreditFor(4));
  auto after = never_takes.Take(seconds(1));
  ASSERT_TRUE(after);
  EXPECT_EQ(after->message.max_actor_steps(), 4u);
  EXPECT_EQ(never_takes.stats().gaps, 1u);
}

TEST_F(PubSub, QosFollowsTheTopicKind) {
  auto history = [](const dds_qos_t* qos) {
    dds_history_kind_t kind;
    int32_t depth;
    EXPECT_TRUE(dds_qget_history(qos, &kind, &depth));
    return std::make_pair(kind, depth);
  };
  auto durability = [](const dds_qos_t* qos) {
    dds_durability_kind_t kind;
    EXPECT_TRUE(dds_qget_durability(qos, &kind));
    return kind;
  };
  auto reliability = [](const dds_qos_t* qos) {
    dds_reliability_kind_t kind;
    dds_duration_t blocking;
    EXPECT_TRUE(dds_qget_reliability(qos, &kind, &blocking));
    return std::make_pair(kind, blocking);
  };

  const Qos weights_writer = WriterQos(kWeightsTopic);
  EXPECT_EQ(durability(weights_writer.get()), DDS_DURABILITY_TRANSIENT_LOCAL);
  EXPECT_EQ(history(weights_writer.get()), std::make_pair(DDS_HISTORY_KEEP_LAST, 1));
  EXPECT_EQ(reliability(weights_writer.get()).first, DDS_RELIABILITY_RELIABLE);
  dds_history_kind_t service_history;
  int32_t service_depth, unused;
  dds_duration_t cleanup;
  ASSERT_TRUE(dds_qget_durability_service(weights_writer.get(), &cleanup, &service_history,
                                          &service_depth, &unused, &unused, &unused));
  EXPECT_EQ(service_history, DDS_HISTORY_KEEP_LAST);
  EXPECT_EQ(service_depth, 1);

  const Qos data_writer = WriterQos(kTransitionsTopic);
  EXPECT_EQ(durability(data_writer.get()), DDS_DURABILITY_VOLATILE);
  EXPECT_EQ(history(data_writer.get()).first, DDS_HISTORY_KEEP_ALL);
  EXPECT_EQ(reliability(data_writer.get()), std::make_pair(DDS_RELIABILITY_RELIABLE, DDS_SECS(10)));
  // A topic with a writer depth: kept-last for its writer only; its readers keep all.
  EXPECT_EQ(history(WriterQos(kCreditTopic).get()),
            std::make_pair(DDS_HISTORY_KEEP_LAST, kCreditTopic.writer_depth));
  EXPECT_EQ(history(ReaderQos(kCreditTopic).get()).first, DDS_HISTORY_KEEP_ALL);

  // What the reader was really created with, and the partition it lives in.
  Subscriber<msg::TransitionBatch> subscriber(receiver_, kTransitionsTopic);
  Qos reader(dds_create_qos());
  ASSERT_EQ(dds_get_qos(subscriber.reader(), reader.get()), DDS_RETCODE_OK);
  EXPECT_EQ(durability(reader.get()), DDS_DURABILITY_VOLATILE);
  EXPECT_EQ(history(reader.get()).first, DDS_HISTORY_KEEP_ALL);
  int32_t max_samples, max_instances, max_per_instance;
  ASSERT_TRUE(
      dds_qget_resource_limits(reader.get(), &max_samples, &max_instances, &max_per_instance));
  EXPECT_EQ(max_samples, kTransitionsTopic.max_samples);
  Qos subscriber_qos(dds_create_qos());
  ASSERT_EQ(dds_get_qos(dds_get_parent(subscriber.reader()), subscriber_qos.get()), DDS_RETCODE_OK);
  uint32_t partitions = 0;
  char** names = nullptr;
  ASSERT_TRUE(dds_qget_partition(subscriber_qos.get(), &partitions, &names));
  ASSERT_EQ(partitions, 1u);
  EXPECT_EQ(names[0], run_);
  dds_free(names[0]);
  dds_free(names);
}

TEST_F(PubSub, WaitSetReportsWhichSubscribersHoldData) {
  Subscriber<msg::Credit> credit(receiver_, kCreditTopic);
  Subscriber<msg::Control> control(receiver_, kControlTopic);
  WaitSet waitset(receiver_);
  EXPECT_EQ(waitset.Attach(credit), 0u);
  EXPECT_EQ(waitset.Attach(control), 1u);
  const auto start = Clock::now();
  EXPECT_TRUE(waitset.Wait(milliseconds(100)).empty());
  EXPECT_GE(Clock::now() - start, milliseconds(95));

  Publisher<msg::Control> control_out(sender_, kControlTopic);
  ASSERT_TRUE(WaitForMatched(control_out, 1, seconds(5)));
  msg::Control stop;
  stop.set_command(msg::Control::COMMAND_STOP);
  control_out.Publish(stop);
  EXPECT_EQ(waitset.Wait(seconds(1)), std::vector<size_t>{1});
  ASSERT_TRUE(control.Poll());

  Publisher<msg::Credit> credit_out(sender_, kCreditTopic);
  ASSERT_TRUE(WaitForMatched(credit_out, 1, seconds(5)));
  credit_out.Publish(CreditFor(1));
  control_out.Publish(stop);
  EXPECT_EQ(waitset.Wait(seconds(1)), (std::vector<size_t>{0, 1}));
}

}  // namespace
}  // namespace unthrottle::wire
