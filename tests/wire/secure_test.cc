// The secure profile with the test PKI of deploy/dds/make_test_pki.sh: authenticated
// participants of one run exchange data across processes; a participant without
// credentials is never matched.

#include <gtest/gtest.h>
#include <stdlib.h>
#include <unistd.h>

#include <filesystem>

#include "proto/wire/pubsub.h"
#include "tests/wire/fixtures.h"
#include "tests/wire/peer_process.h"

namespace unthrottle::wire {
namespace {

using std::chrono::seconds;
using testing::Options;
using testing::PeerProcess;
using testing::UniqueRunId;

class Secure : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    pki_ = new std::filesystem::path(std::filesystem::temp_directory_path() /
                                     ("wire-pki-" + std::to_string(getpid())));
    const std::string command = std::string(MAKE_TEST_PKI) + " " + pki_->string() + " >/dev/null";
    ASSERT_EQ(std::system(command.c_str()), 0) << command;
    // Inherited by the peer processes too.
    setenv("UNTHROTTLE_DDS_PKI", pki_->c_str(), 1);
  }
  static void TearDownTestSuite() {
    unsetenv("UNTHROTTLE_DDS_PKI");
    std::filesystem::remove_all(*pki_);
    delete pki_;
  }

  // Publishes one batch for an echo peer with `peer_profile`; true if it came back.
  static bool EchoedBy(const std::string& peer_profile) {
    const std::string run = UniqueRunId("secure");
    Participant participant(Options(run, "learner", "secure"));
    Publisher<msg::SampleBatch> requests(participant, testing::kEchoRequestTopic);
    Subscriber<msg::SampleBatch> replies(participant, testing::kEchoReplyTopic);
    PeerProcess peer({"--profile", peer_profile, "echo", run, "1"});
    // The peer is up either way; only matching may fail.
    EXPECT_EQ(peer.ReadLine(seconds(10)), "waiting");
    if (peer.ReadLine(seconds(4)) != "ready") return false;
    EXPECT_TRUE(WaitForMatched(requests, 1, seconds(5)));
    const msg::SampleBatch sent = testing::LargeSampleBatch(3, 64 * 1024);
    requests.Publish(sent);
    auto reply = replies.Take(seconds(10));
    return reply && reply->message.SerializeAsString() == sent.SerializeAsString();
  }

  static std::filesystem::path* pki_;
};
std::filesystem::path* Secure::pki_ = nullptr;

TEST_F(Secure, AuthenticatedProcessesExchangeData) { EXPECT_TRUE(EchoedBy("secure")); }

TEST_F(Secure, ParticipantWithoutCredentialsIsNeverMatched) { EXPECT_FALSE(EchoedBy("multihost")); }

}  // namespace
}  // namespace unthrottle::wire
