// The other process of the wire tests. It talks to the test through its stdout, one line
// per event, and exits 0 when its part went as expected. A leading "--profile NAME" picks
// the DDS profile (default loopback).
//
//   wire_peer send RUN COUNT PER_BATCH [batched]
//                                        publish COUNT toy batches on `transitions` once a
//                                        reader matched (with PublishBatched if asked);
//                                        print "sent COUNT CHECKSUM"
//   wire_peer echo RUN COUNT             return COUNT SampleBatches from echo_request on
//                                        echo_reply; print "waiting" once its endpoints
//                                        exist and "ready" once both matched
//   wire_peer latest RUN VERSIONS BYTES  publish weights versions 0..VERSIONS-1, print
//                                        "published LAST", then stay for 30 s
//   wire_peer stall RUN                  read kStallTopic but never take; print "ready" once
//                                        a writer matched, then stay for 30 s
//   wire_peer listen RUN TOPIC           read kSilentKeepAllTopic or kSilentKeepLastTopic
//                                        (TOPIC: its name) without taking; print "ready" once
//                                        a writer matched, then stay for 30 s
//   wire_peer beacon SECONDS RUN...      in each run (as sender "peer:RUN"), publish a toy
//                                        batch every 10 ms on `transitions` for SECONDS;
//                                        print "ready" first

#include <chrono>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "proto/wire/pubsub.h"
#include "proto/wire/topics.h"
#include "tests/wire/fixtures.h"

namespace unthrottle::wire::testing {
namespace {

constexpr auto kMatchTimeout = std::chrono::seconds(20);
std::string g_profile = "loopback";

void Say(const std::string& line) {
  std::printf("%s\n", line.c_str());
  std::fflush(stdout);
}

int Send(const std::string& run_id, uint64_t count, uint32_t per_batch, bool batched) {
  Participant participant(Options(run_id, "peer", g_profile));
  Publisher<msg::TransitionBatch> publisher(participant, kTransitionsTopic);
  if (!WaitForMatched(publisher, 1, kMatchTimeout)) return 2;
  uint64_t checksum = Fnv1a("");
  for (uint64_t i = 1; i <= count; ++i) {
    const msg::TransitionBatch batch = ToyBatch(i, per_batch);
    checksum = Fnv1a(batch.SerializeAsString(), checksum);
    if (batched) {
      publisher.PublishBatched(batch);
    } else {
      publisher.Publish(batch);
    }
  }
  if (!publisher.WaitForAcknowledgments(std::chrono::seconds(30))) return 3;
  Say("sent " + std::to_string(count) + " " + std::to_string(checksum));
  return 0;
}

int Echo(const std::string& run_id, uint64_t count) {
  Participant participant(Options(run_id, "peer", g_profile));
  Subscriber<msg::SampleBatch> requests(participant, kEchoRequestTopic);
  Publisher<msg::SampleBatch> replies(participant, kEchoReplyTopic);
  Say("waiting");
  if (!WaitForMatched(replies, 1, kMatchTimeout) || !WaitForMatched(requests, 1, kMatchTimeout))
    return 2;
  Say("ready");
  for (uint64_t i = 0; i < count; ++i) {
    auto request = requests.Take(std::chrono::seconds(20));
    if (!request) return 3;
    replies.Publish(request->message);
  }
  return replies.WaitForAcknowledgments(std::chrono::seconds(20)) ? 0 : 4;
}

int Latest(const std::string& run_id, uint64_t versions, size_t bytes) {
  Participant participant(Options(run_id, "peer", g_profile));
  Publisher<msg::PolicyWeights> publisher(participant, kWeightsTopic);
  for (uint64_t version = 0; version < versions; ++version)
    publisher.Publish(Weights(version, bytes));
  Say("published " + std::to_string(versions - 1));
  std::this_thread::sleep_for(std::chrono::seconds(30));
  return 0;
}

int Stall(const std::string& run_id) {
  Participant participant(Options(run_id, "peer", g_profile));
  Subscriber<msg::SampleBatch> subscriber(participant, kStallTopic);
  if (!WaitForMatched(subscriber, 1, kMatchTimeout)) return 2;
  Say("ready");
  std::this_thread::sleep_for(std::chrono::seconds(30));
  return 0;
}

int Listen(const std::string& run_id, const std::string& topic) {
  Participant participant(Options(run_id, "peer", g_profile));
  Subscriber<msg::SampleBatch> subscriber(
      participant, topic == kSilentKeepLastTopic.name ? kSilentKeepLastTopic : kSilentKeepAllTopic);
  if (!WaitForMatched(subscriber, 1, kMatchTimeout)) return 2;
  Say("ready");
  std::this_thread::sleep_for(std::chrono::seconds(30));
  return 0;
}

int Beacon(double seconds, const std::vector<std::string>& run_ids) {
  std::vector<std::unique_ptr<Participant>> participants;
  std::vector<std::unique_ptr<Publisher<msg::TransitionBatch>>> publishers;
  for (const std::string& run_id : run_ids) {
    participants.push_back(
        std::make_unique<Participant>(Options(run_id, "peer:" + run_id, g_profile)));
    publishers.push_back(
        std::make_unique<Publisher<msg::TransitionBatch>>(*participants.back(), kTransitionsTopic));
  }
  Say("ready");
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  for (uint64_t i = 1; std::chrono::steady_clock::now() < end; ++i) {
    for (auto& publisher : publishers) publisher->Publish(ToyBatch(i, 1));
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return 0;
}

int Main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  if (args.size() >= 2 && args[0] == "--profile") {
    g_profile = args[1];
    args.erase(args.begin(), args.begin() + 2);
  }
  if ((args.size() == 4 || (args.size() == 5 && args[4] == "batched")) && args[0] == "send")
    return Send(args[1], std::stoull(args[2]), static_cast<uint32_t>(std::stoul(args[3])),
                args.size() == 5);
  if (args.size() == 3 && args[0] == "echo") return Echo(args[1], std::stoull(args[2]));
  if (args.size() == 4 && args[0] == "latest")
    return Latest(args[1], std::stoull(args[2]), std::stoull(args[3]));
  if (args.size() == 2 && args[0] == "stall") return Stall(args[1]);
  if (args.size() == 3 && args[0] == "listen") return Listen(args[1], args[2]);
  if (args.size() >= 3 && args[0] == "beacon")
    return Beacon(std::stod(args[1]), {args.begin() + 2, args.end()});
  std::fprintf(stderr, "usage: see the top of tests/wire/wire_peer.cc\n");
  return 64;
}

}  // namespace
}  // namespace unthrottle::wire::testing

int main(int argc, char** argv) {
  try {
    return unthrottle::wire::testing::Main(argc, argv);
  } catch (const std::exception& error) {
    std::fprintf(stderr, "wire_peer: %s\n", error.what());
    return 1;
  }
}
