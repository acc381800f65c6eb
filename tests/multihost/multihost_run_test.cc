// A lockstep run across two hosts (two network namespaces joined by a veth pair): replay,
// learner and evaluator on host a, the actor on host b, each role started by hand from its
// executable with the run folder's resolved config and unicast peers, and a stand-in for the
// launcher (multihost_peer stop-after-final) that stops the run after the final evaluation.
// Lockstep computes what a single loop computes, so the curve is byte for byte the one of the
// same seed run embedded on one host; over the plain multi-host profile and over the secure
// one (authenticated, encrypted).

#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "deploy/launcher.h"
#include "deploy/run_folder.h"
#include "tests/deploy/run_test_util.h"
#include "tests/multihost/test_network.h"
#include "tests/multihost/test_pki.h"

namespace unthrottle::multihost {
namespace {

namespace fs = std::filesystem;
using deploy::testing::ReadFile;
using deploy::testing::SmallToyRun;
using deploy::testing::TempDir;
using std::chrono::seconds;

constexpr uint64_t kSeed = 3;
constexpr int64_t kSteps = 800;  // evaluations at 400 and the final one at 800

std::string Tail(const fs::path& log) {
  const std::string text = ReadFile(log);
  return text.size() > 3000 ? text.substr(text.size() - 3000) : text;
}

// The curve of the run on one host, embedded (computed once).
const std::string& SingleHostCurve() {
  static const std::string* curve = [] {
    TempDir dir("multihost-reference");
    deploy::LaunchOptions options;
    options.config = SmallToyRun(kSeed, kSteps, "embedded");
    options.run_dir = dir.path() / "run";
    const deploy::RunOutcome outcome = deploy::LaunchRun(options);
    return new std::string(outcome.completed ? ReadFile(options.run_dir / "curve.csv") : "");
  }();
  return *curve;
}

// Runs the same config across the two hosts with `profile`; the curve, or a failure.
std::optional<std::string> CurveAcrossHosts(const std::string& profile, const fs::path& run_dir) {
  const TestNetwork network;
  config::RunConfig config = SmallToyRun(kSeed, kSteps, "process");
  config.mutable_dds()->set_profile(profile);
  config.mutable_dds()->add_peers(network.a().address);
  config.mutable_dds()->add_peers(network.b().address);
  const config::RunConfig resolved = deploy::ResolveRunConfig(config);
  deploy::PrepareRunFolder(resolved, run_dir);
  const std::string config_file = (run_dir / "config.txtpb").string();
  fs::create_directories(run_dir / "logs");

  auto role = [&](const Host& host, const std::string& name, std::vector<std::string> extra) {
    std::vector<std::string> argv{std::string(ROLE_BIN_DIR) + "/unthrottle-" + name, "--config",
                                  config_file, "--run-dir", run_dir.string()};
    argv.insert(argv.end(), extra.begin(), extra.end());
    return std::make_unique<NamespaceProcess>(host.netns, argv, run_dir / "logs" / (name + ".log"));
  };
  const auto started = std::chrono::steady_clock::now();
  std::vector<std::unique_ptr<NamespaceProcess>> roles;
  roles.push_back(role(network.a(), "replay", {}));
  roles.push_back(role(network.a(), "learner", {}));
  roles.push_back(role(network.a(), "evaluator", {}));
  roles.push_back(role(network.b(), "actor", {"--actor-id", "0"}));
  NamespaceProcess launcher(network.a().netns,
                            {MULTIHOST_PEER, "stop-after-final", config_file, "90"},
                            run_dir / "logs" / "launcher.log");

  const std::optional<std::string> final_line = [&]() -> std::optional<std::string> {
    for (;;) {
      std::optional<std::string> line = launcher.ReadLine(std::chrono::seconds(100));
      if (!line || line->rfind("final ", 0) == 0) return line;
    }
  }();
  std::printf("%s: final evaluation %.1f s after the roles were started\n", profile.c_str(),
              std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count());
  bool clean = final_line == "final " + std::to_string(kSteps);
  EXPECT_TRUE(clean) << "no final evaluation; launcher log:\n" << Tail(launcher.log());
  EXPECT_EQ(launcher.Wait(std::chrono::seconds(15)), 0) << Tail(launcher.log());
  // After the STOP every role ends by itself.
  for (const auto& process : roles) {
    std::optional<int> status = process->Wait(std::chrono::seconds(20));
    EXPECT_TRUE(status) << process->log() << " did not end:\n" << Tail(process->log());
    if (!status) status = process->Stop(std::chrono::seconds(5));
    EXPECT_EQ(status, 0) << process->log() << ":\n" << Tail(process->log());
    clean = clean && status == 0;
  }
  if (!clean) return std::nullopt;
  return ReadFile(run_dir / "curve.csv");
}

class MultiHost : public ::testing::Test {
 protected:
  void SetUp() override {
    if (const std::optional<std::string> why = TestNetwork::Unavailable())
      GTEST_SKIP() << "two-host test skipped: " << *why;
  }
};

TEST_F(MultiHost, LockstepRunAcrossTwoHostsGivesTheSingleHostCurve) {
  ASSERT_FALSE(SingleHostCurve().empty()) << "the single-host run did not complete";
  TempDir dir("multihost-plain");
  const std::optional<std::string> curve = CurveAcrossHosts("multihost", dir.path() / "run");
  ASSERT_TRUE(curve);
  EXPECT_EQ(*curve, SingleHostCurve());
}

TEST_F(MultiHost, SecureLockstepRunAcrossTwoHostsGivesTheSingleHostCurve) {
  ASSERT_FALSE(SingleHostCurve().empty()) << "the single-host run did not complete";
  const TestPki pki;
  TempDir dir("multihost-secure");
  const std::optional<std::string> curve = CurveAcrossHosts("secure", dir.path() / "run");
  ASSERT_TRUE(curve);
  EXPECT_EQ(*curve, SingleHostCurve());
}

}  // namespace
}  // namespace unthrottle::multihost
