#include "proto/wire/hop_times.h"

#include <gtest/gtest.h>

#include "proto/wire/pubsub.h"
#include "tests/wire/fixtures.h"

namespace unthrottle::wire {
namespace {

using std::chrono::seconds;

// A topic of this test's own: the counters are per topic name and process-wide.
constexpr TopicSpec kTimedTopic{"hop_times_test", TopicKind::kData};

TEST(HopTimes, CountEveryWriteAndEveryTakeOfARoleButNotAnObserversTakes) {
  const std::string run = testing::UniqueRunId("hops");
  Participant sender(testing::Options(run, "sender"));
  Participant receiver(testing::Options(run, "receiver"));
  Subscriber<msg::Credit> member(receiver, kTimedTopic);
  Subscriber<msg::Credit> observer(receiver, kTimedTopic, ReaderKind::kObserver);
  Publisher<msg::Credit> publisher(sender, kTimedTopic);
  ASSERT_TRUE(WaitForMatched(publisher, 2, seconds(5)));
  ResetHopTimes();

  msg::Credit credit;
  for (int i = 1; i <= 20; ++i) {
    credit.set_max_actor_steps(i);
    publisher.Publish(credit);
  }
  for (int i = 1; i <= 20; ++i) {
    ASSERT_TRUE(member.Take(seconds(5))) << "message " << i;
    ASSERT_TRUE(observer.Take(seconds(5))) << "message " << i;
  }
  const HopTimes times = ReadHopTimes().at(kTimedTopic.name);
  EXPECT_EQ(times.written, 20u);
  EXPECT_EQ(times.taken, 20u) << "the observer's takes are not on a role's path";
  EXPECT_GT(times.write_ns, 0u);
  EXPECT_GT(times.transit_ns, times.write_ns / 20) << "a take comes after its write began";
  EXPECT_GT(times.encode_ns + times.decode_ns, 0u);

  ResetHopTimes();
  const HopTimes reset = ReadHopTimes().at(kTimedTopic.name);
  EXPECT_EQ(reset.written + reset.taken + reset.write_ns + reset.transit_ns, 0u);
}

}  // namespace
}  // namespace unthrottle::wire
