// The secure profile with the test PKI of deploy/dds/make_test_pki.sh: authenticated
// participants of one run exchange data across processes; a participant without
// credentials, or with credentials of another authority, is never matched: it neither reads
// what the run sends nor gets what it sends read. (tests/multihost/wire_capture_test.cc
// checks that the payload is not readable on the wire.)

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
    pki_ = new std::filesystem::path(MakePki("wire-pki-"));
    other_pki_ = new std::filesystem::path(MakePki("wire-other-pki-"));
    // Inherited by the peer processes too.
    setenv("UNTHROTTLE_DDS_PKI", pki_->c_str(), 1);
  }
  static void TearDownTestSuite() {
    unsetenv("UNTHROTTLE_DDS_PKI");
    for (std::filesystem::path* pki : {pki_, other_pki_}) {
      std::filesystem::remove_all(*pki);
      delete pki;
    }
  }

  // A fresh test PKI: its own CAs, so another one's certificates do not verify against it.
  static std::filesystem::path MakePki(const std::string& name) {
    const std::filesystem::path folder =
        std::filesystem::temp_directory_path() / (name + std::to_string(getpid()));
    const std::string command = std::string(MAKE_TEST_PKI) + " " + folder.string() + " >/dev/null";
    EXPECT_EQ(std::system(command.c_str()), 0) << command;
    return folder;
  }

  // Publishes one batch for an echo peer with `peer_profile` and, when given, the
  // certificates in `peer_pki` instead of the run's; true if it came back.
  static bool EchoedBy(const std::string& peer_profile,
                       const std::filesystem::path* peer_pki = nullptr) {
    const std::string run = UniqueRunId("secure");
    Participant participant(Options(run, "learner", "secure"));
    Publisher<msg::SampleBatch> requests(participant, testing::kEchoRequestTopic);
    Subscriber<msg::SampleBatch> replies(participant, testing::kEchoReplyTopic);
    // Cyclone reads $UNTHROTTLE_DDS_PKI when a domain is created: ours exists already, the
    // peer's environment is taken when it starts.
    if (peer_pki != nullptr) setenv("UNTHROTTLE_DDS_PKI", peer_pki->c_str(), 1);
    PeerProcess peer({"--profile", peer_profile, "echo", run, "1"});
    setenv("UNTHROTTLE_DDS_PKI", pki_->c_str(), 1);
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
  static std::filesystem::path* other_pki_;
};
std::filesystem::path* Secure::pki_ = nullptr;
std::filesystem::path* Secure::other_pki_ = nullptr;

TEST_F(Secure, AuthenticatedProcessesExchangeData) { EXPECT_TRUE(EchoedBy("secure")); }

TEST_F(Secure, ParticipantWithoutCredentialsIsNeverMatched) { EXPECT_FALSE(EchoedBy("multihost")); }

TEST_F(Secure, ParticipantWithCredentialsOfAnotherAuthorityIsNeverMatched) {
  // Well-formed certificates and signed documents, from CAs the run does not trust.
  EXPECT_FALSE(EchoedBy("secure", other_pki_));
}

TEST_F(Secure, ParticipantsOfAnotherAuthorityExchangeAmongThemselves) {
  // The other PKI is a valid one: with it on both sides the exchange works, so the test
  // above fails for the reason it names, not for broken certificates.
  setenv("UNTHROTTLE_DDS_PKI", other_pki_->c_str(), 1);
  const bool echoed = EchoedBy("secure", other_pki_);
  EXPECT_TRUE(echoed);
}

}  // namespace
}  // namespace unthrottle::wire
