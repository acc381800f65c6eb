#include "proto/wire/domain_config.h"

#include <gtest/gtest.h>
#include <stdlib.h>

#include <fstream>

#include "proto/wire/error.h"

namespace unthrottle::wire {
namespace {

ParticipantOptions OptionsFor(const std::string& run_id) {
  ParticipantOptions options;
  options.run_id = run_id;
  options.sender = "test";
  return options;
}

std::string ErrorOf(const ParticipantOptions& options) {
  try {
    DomainConfig(options);
  } catch (const WireError& error) {
    return error.what();
  }
  return "";
}

TEST(DomainConfig, StartsFromTheProfileFileOfTheSourceTree) {
  const std::string config = DomainConfig(OptionsFor("run-1"));
  EXPECT_EQ(config.rfind("file://", 0), 0u) << config;
  EXPECT_NE(config.find("deploy/dds/loopback.xml,"), std::string::npos) << config;
}

TEST(DomainConfig, CarriesTheRunTagNetworkDomainAndPeers) {
  ParticipantOptions options = OptionsFor("sweep_3.seed-1");
  options.domain_id = 17;
  options.peers = {"10.0.0.2", "host-b:7410"};
  const std::string config = DomainConfig(options);
  EXPECT_NE(config.find("<Tag>sweep_3.seed-1</Tag>"), std::string::npos) << config;
  EXPECT_NE(config.find("<ExternalDomainId>17</ExternalDomainId>"), std::string::npos) << config;
  EXPECT_NE(config.find("<Peer address=\"10.0.0.2\"/><Peer address=\"host-b:7410\"/>"),
            std::string::npos)
      << config;
}

TEST(DomainConfig, RejectsRunIdsThatCannotNameAPartition) {
  for (const std::string bad : {"", "two words", "run*", "a<b", "x/y"}) {
    const std::string error = ErrorOf(OptionsFor(bad));
    EXPECT_NE(error.find("run id \"" + bad + "\""), std::string::npos) << error;
  }
  EXPECT_NE(ErrorOf(OptionsFor(std::string(101, 'a'))).find("1 to 100 characters"),
            std::string::npos);
}

TEST(DomainConfig, RejectsAParticipantWithoutSender) {
  ParticipantOptions options = OptionsFor("run");
  options.sender.clear();
  EXPECT_NE(ErrorOf(options).find("needs a sender name"), std::string::npos);
}

TEST(DomainConfig, RejectsPeersWithMarkupAndDomainsOutOfRange) {
  ParticipantOptions peer = OptionsFor("run");
  peer.peers = {"host\"/><Evil/>"};
  EXPECT_NE(ErrorOf(peer).find("DDS peer"), std::string::npos);
  ParticipantOptions domain = OptionsFor("run");
  domain.domain_id = 231;
  EXPECT_NE(ErrorOf(domain).find("domain id 231"), std::string::npos);
}

TEST(DomainConfig, MissingProfileNamesProfileAndFile) {
  ParticipantOptions options = OptionsFor("run");
  options.profile = "nosuch";
  const std::string error = ErrorOf(options);
  EXPECT_NE(error.find("DDS profile \"nosuch\""), std::string::npos) << error;
  EXPECT_NE(error.find("nosuch.xml"), std::string::npos) << error;
}

TEST(DomainConfig, EnvironmentOverridesTheProfileFolder) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("wire-profiles-" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "custom.xml") << "<CycloneDDS/>\n";
  setenv("UNTHROTTLE_DDS_DIR", dir.c_str(), 1);
  EXPECT_EQ(ProfilePath("custom"), dir / "custom.xml");
  EXPECT_THROW(ProfilePath("loopback"), WireError);
  unsetenv("UNTHROTTLE_DDS_DIR");
  EXPECT_NO_THROW(ProfilePath("loopback"));
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace unthrottle::wire
