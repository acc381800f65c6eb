// Two runs on one machine, each with a participant in this process and one in a peer
// process: a run's participants find each other across processes, and never anything of the
// other run, neither its data nor its participants in discovery.

#include <gtest/gtest.h>

#include <set>
#include <thread>

#include "proto/wire/pubsub.h"
#include "proto/wire/topics.h"
#include "tests/wire/fixtures.h"
#include "tests/wire/peer_process.h"

namespace unthrottle::wire {
namespace {

using std::chrono::milliseconds;
using std::chrono::seconds;
using testing::Options;
using testing::PeerProcess;
using testing::UniqueRunId;

// The names of the live participants a participant's discovery knows, itself included.
std::set<std::string> DiscoveredParticipants(dds_entity_t builtin_reader) {
  std::set<std::string> names;
  void* samples[64] = {};
  dds_sample_info_t infos[64];
  const dds_return_t count = dds_read(builtin_reader, samples, infos, 64, 64);
  for (dds_return_t i = 0; i < count; ++i) {
    if (!infos[i].valid_data || infos[i].instance_state != DDS_IST_ALIVE) continue;
    const auto* participant = static_cast<const dds_builtintopic_participant_t*>(samples[i]);
    char* name = nullptr;
    if (participant->qos != nullptr && dds_qget_entity_name(participant->qos, &name)) {
      names.insert(name);
      dds_free(name);
    } else {
      names.insert("<unnamed>");
    }
  }
  if (count > 0) dds_return_loan(builtin_reader, samples, count);
  return names;
}

struct RunSide {
  RunSide(const std::string& run_id, const std::string& name)
      : run(run_id),
        participant(Options(run_id, name)),
        subscriber(participant, kTransitionsTopic),
        builtin(dds_create_reader(participant.handle(), DDS_BUILTIN_TOPIC_DCPSPARTICIPANT, nullptr,
                                  nullptr)) {}
  std::string run;
  Participant participant;
  Subscriber<msg::TransitionBatch> subscriber;
  dds_entity_t builtin;
  std::set<std::string> senders;
};

TEST(Isolation, TwoRunsNeitherReceiveFromNorDiscoverEachOther) {
  RunSide a(UniqueRunId("iso-a"), "test:a");
  RunSide b(UniqueRunId("iso-b"), "test:b");
  ASSERT_NE(a.participant.local_domain(), b.participant.local_domain());
  // Run b also publishes from this process, on the very topic run a listens to.
  Publisher<msg::TransitionBatch> b_local(b.participant, kTransitionsTopic);
  PeerProcess peer({"beacon", "5", a.run, b.run});
  ASSERT_EQ(peer.ReadLine(seconds(10)), "ready");

  ASSERT_TRUE(WaitForMatched(a.subscriber, 1, seconds(5)));
  ASSERT_TRUE(WaitForMatched(b.subscriber, 2, seconds(5)));
  const auto end = std::chrono::steady_clock::now() + milliseconds(1500);
  for (uint64_t i = 1; std::chrono::steady_clock::now() < end; ++i) {
    b_local.Publish(testing::ToyBatch(i, 1));
    for (RunSide* side : {&a, &b})
      while (auto received = side->subscriber.Poll()) side->senders.insert(received->sender);
    std::this_thread::sleep_for(milliseconds(10));
  }

  EXPECT_EQ(a.senders, (std::set<std::string>{"peer:" + a.run}));
  EXPECT_EQ(b.senders, (std::set<std::string>{"test:b", "peer:" + b.run}));
  EXPECT_EQ(a.subscriber.MatchedWriters(), 1);
  EXPECT_EQ(b.subscriber.MatchedWriters(), 2);
  for (RunSide* side : {&a, &b}) {
    EXPECT_EQ(side->subscriber.stats().foreign, 0u) << "not even stray traffic arrives";
    EXPECT_EQ(side->subscriber.stats().gaps, 0u);
  }
  EXPECT_EQ(DiscoveredParticipants(a.builtin), (std::set<std::string>{"test:a", "peer:" + a.run}));
  EXPECT_EQ(DiscoveredParticipants(b.builtin), (std::set<std::string>{"test:b", "peer:" + b.run}));
}

}  // namespace
}  // namespace unthrottle::wire
