// What each multi-host profile puts on the wire: a process on host b sends messages carrying
// a marker string to a process on host a while every frame crossing a's end of the veth pair
// is captured. Over the plain profile the marker is there to read; over the secure profile
// the same exchange shows RTPS traffic but neither the marker nor the topic's name.

#include <gtest/gtest.h>
#include <unistd.h>

#include <memory>
#include <optional>
#include <string>

#include "tests/deploy/run_test_util.h"
#include "tests/multihost/packet_capture.h"
#include "tests/multihost/test_network.h"
#include "tests/multihost/test_pki.h"

namespace unthrottle::multihost {
namespace {

using deploy::testing::ReadFile;
using deploy::testing::TempDir;
using std::chrono::seconds;

constexpr int kMessages = 20;

struct Exchange {
  bool delivered = false;
  uint64_t frames = 0;
  uint64_t rtps_frames = 0;    // frames with an RTPS header ("RTPS" magic)
  uint64_t marker_frames = 0;  // frames holding the marker
  uint64_t topic_frames = 0;   // frames holding the topic's name
};

// kMessages marked messages from b to a over `profile`, with a's interface captured.
Exchange MarkedExchange(const std::string& profile) {
  static int counter = 0;
  const std::string run = "capture-" + std::to_string(getpid()) + "-" + std::to_string(counter++);
  // Printable and unlikely anywhere else: a frame holds it only if the payload is in clear.
  const std::string marker = "UNTHROTTLE-MARKER-" + std::to_string(getpid()) + "-7f3a9c";
  TempDir logs("wire-capture");
  const TestNetwork network;
  PacketCapture capture(network.a().netns, network.a().interface);
  auto peer = [&](const Host& host, const std::string& role) {
    return std::make_unique<NamespaceProcess>(
        host.netns,
        std::vector<std::string>{MULTIHOST_PEER, role, profile, run, marker,
                                 std::to_string(kMessages), network.a().address,
                                 network.b().address},
        logs.path() / (role + ".log"));
  };
  const auto receiver = peer(network.a(), "receive");
  const auto sender = peer(network.b(), "send");

  Exchange exchange;
  EXPECT_EQ(receiver->ReadLine(std::chrono::seconds(30)), "ready") << ReadFile(receiver->log());
  exchange.delivered =
      receiver->ReadLine(std::chrono::seconds(30)) == "received " + std::to_string(kMessages);
  EXPECT_EQ(sender->ReadLine(std::chrono::seconds(30)), "sent " + std::to_string(kMessages))
      << ReadFile(sender->log());
  EXPECT_EQ(receiver->Wait(std::chrono::seconds(10)), 0) << ReadFile(receiver->log());
  EXPECT_EQ(sender->Wait(std::chrono::seconds(10)), 0) << ReadFile(sender->log());
  capture.Stop();
  exchange.frames = capture.frames();
  exchange.rtps_frames = capture.FramesContaining("RTPS");
  exchange.marker_frames = capture.FramesContaining(marker);
  exchange.topic_frames = capture.FramesContaining("marked");
  std::printf("%s: %llu frames, %llu RTPS, %llu with the marker, %llu with the topic name\n",
              profile.c_str(), static_cast<unsigned long long>(exchange.frames),
              static_cast<unsigned long long>(exchange.rtps_frames),
              static_cast<unsigned long long>(exchange.marker_frames),
              static_cast<unsigned long long>(exchange.topic_frames));
  return exchange;
}

class WireCapture : public ::testing::Test {
 protected:
  void SetUp() override {
    if (const std::optional<std::string> why = TestNetwork::Unavailable())
      GTEST_SKIP() << "two-host test skipped: " << *why;
  }
};

TEST_F(WireCapture, PlainProfileCarriesThePayloadInTheClear) {
  const Exchange exchange = MarkedExchange("multihost");
  EXPECT_TRUE(exchange.delivered);
  EXPECT_GT(exchange.rtps_frames, 0u);
  EXPECT_GT(exchange.marker_frames, 0u)
      << "the capture does not see the plain payload: it could not tell encryption either";
  EXPECT_GT(exchange.topic_frames, 0u);
}

TEST_F(WireCapture, SecureProfileCarriesNeitherPayloadNorTopicNamesInTheClear) {
  const TestPki pki;
  const Exchange exchange = MarkedExchange("secure");
  EXPECT_TRUE(exchange.delivered);
  EXPECT_GT(exchange.rtps_frames, 0u) << "the capture saw none of the exchange";
  EXPECT_EQ(exchange.marker_frames, 0u) << "the payload crossed the wire readable";
  EXPECT_EQ(exchange.topic_frames, 0u) << "discovery showed the topic's name";
}

}  // namespace
}  // namespace unthrottle::multihost
