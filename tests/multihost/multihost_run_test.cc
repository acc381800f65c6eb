// A lockstep run across two hosts (two network namespaces joined by a veth pair): replay,
// learner and evaluator on host a, the actor on host b, each role started by hand from its
// executable with the run folder's resolved config and unicast peers, and a stand-in for the
// launcher (multihost_peer stop-after-final) that stops the run after the final evaluation.
// Lockstep computes what a single loop computes, so the curve is byte for byte the one of the
// same seed run embedded on one host; over the plain multi-host profile and over the secure
// one (authenticated, encrypted). And network faults: a free-running run with one actor on
// each host, host b's link down for 5 s (the run completes, every step stored once) or for
// good (its actor is declared lost and the run completes with the other one).

#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "deploy/launcher.h"
#include "deploy/run_folder.h"
#include "proto/unthrottle/stats_keys.h"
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

// What a run across the two hosts left behind.
struct AcrossHosts {
  bool completed = false;  // the final evaluation came and every role on host a ended cleanly
  std::string curve;       // curve.csv
  // The last stats of the replay and of the learner, as the stand-in launcher printed them.
  std::map<std::string, std::map<std::string, double>> stats;
  // With host b cut off: how each role there ended (nullopt: it did not, and was stopped), and
  // when, by the wall clock, with its log.
  struct Ended {
    std::optional<int> status;
    std::chrono::system_clock::time_point at;
    fs::path log;
  };
  std::vector<Ended> on_b;
};

// Runs `config` (its profile, process mode) across the two hosts: replay, learner, evaluator
// and the actors below `actors_on_a` on host a, the other actors on host b; `during` runs once
// the roles are started (a fault to inject), then the run goes to its end. With `b_cut_off`
// the roles on host b never hear the STOP: each gets 90 s more to end by itself (an actor
// that hears no credit takes the replay for lost after 60 s), and is stopped if it does not.
AcrossHosts RunAcrossHosts(const TestNetwork& network, config::RunConfig config,
                           const fs::path& run_dir, int actors_on_a,
                           const std::function<void()>& during = {}, bool b_cut_off = false) {
  config.mutable_dds()->add_peers(network.a().address);
  config.mutable_dds()->add_peers(network.b().address);
  const config::RunConfig resolved = deploy::ResolveRunConfig(config);
  deploy::PrepareRunFolder(resolved, run_dir);
  const std::string config_file = (run_dir / "config.txtpb").string();
  fs::create_directories(run_dir / "logs");

  auto role = [&](const Host& host, const std::string& name, const std::string& log,
                  std::vector<std::string> extra) {
    // The role logs to stdout, which nobody reads here: into its log with its stderr.
    std::vector<std::string> argv{"sh",
                                  "-c",
                                  "exec \"$0\" \"$@\" >&2",
                                  std::string(ROLE_BIN_DIR) + "/unthrottle-" + name,
                                  "--config",
                                  config_file,
                                  "--run-dir",
                                  run_dir.string()};
    argv.insert(argv.end(), extra.begin(), extra.end());
    return std::make_unique<NamespaceProcess>(host.netns, argv, run_dir / "logs" / (log + ".log"));
  };
  const auto started = std::chrono::steady_clock::now();
  std::vector<std::unique_ptr<NamespaceProcess>> on_a, on_b;
  on_a.push_back(role(network.a(), "replay", "replay", {}));
  on_a.push_back(role(network.a(), "learner", "learner", {}));
  on_a.push_back(role(network.a(), "evaluator", "evaluator", {}));
  for (int actor = 0; actor < resolved.actor().num_actors(); ++actor) {
    (actor < actors_on_a ? on_a : on_b)
        .push_back(role(actor < actors_on_a ? network.a() : network.b(), "actor",
                        "actor-" + std::to_string(actor), {"--actor-id", std::to_string(actor)}));
  }
  NamespaceProcess launcher(network.a().netns,
                            {MULTIHOST_PEER, "stop-after-final", config_file, "150"},
                            run_dir / "logs" / "launcher.log");
  if (during) during();

  AcrossHosts outcome;
  const std::optional<std::string> final_line = [&]() -> std::optional<std::string> {
    for (;;) {
      std::optional<std::string> line = launcher.ReadLine(std::chrono::seconds(160));
      if (!line || line->rfind("final ", 0) == 0) return line;
    }
  }();
  std::printf("%s: final evaluation %.1f s after the roles were started\n",
              config.dds().profile().c_str(),
              std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count());
  bool clean = final_line == "final " + std::to_string(resolved.total_steps());
  EXPECT_TRUE(clean) << "no final evaluation; launcher log:\n" << Tail(launcher.log());
  while (std::optional<std::string> line = launcher.ReadLine(std::chrono::seconds(20))) {
    std::istringstream words(*line);
    std::string word, sender;
    if (!(words >> word >> sender) || word != "stats") continue;
    while (words >> word) {
      const size_t equals = word.find('=');
      if (equals != std::string::npos)
        outcome.stats[sender][word.substr(0, equals)] = std::stod(word.substr(equals + 1));
    }
  }
  EXPECT_EQ(launcher.Wait(std::chrono::seconds(15)), 0) << Tail(launcher.log());
  // After the STOP every role ends by itself (on host b, only if it can hear it).
  for (const auto& process : on_a) {
    std::optional<int> status = process->Wait(std::chrono::seconds(20));
    EXPECT_TRUE(status) << process->log() << " did not end:\n" << Tail(process->log());
    if (!status) status = process->Stop(std::chrono::seconds(5));
    EXPECT_EQ(status, 0) << process->log() << ":\n" << Tail(process->log());
    clean = clean && status == 0;
  }
  for (const auto& process : on_b) {
    std::optional<int> status = process->Wait(std::chrono::seconds(b_cut_off ? 90 : 20));
    if (b_cut_off) {
      outcome.on_b.push_back({status, std::chrono::system_clock::now(), process->log()});
      if (!status) process->Stop(std::chrono::seconds(2));
      continue;
    }
    EXPECT_EQ(status, 0) << process->log() << ":\n" << Tail(process->log());
    if (!status) process->Stop(std::chrono::seconds(5));
    clean = clean && status == 0;
  }
  outcome.completed = clean;
  if (clean) outcome.curve = ReadFile(run_dir / "curve.csv");
  return outcome;
}

// Runs the same config across the two hosts with `profile`, the actor on host b; the curve, or
// a failure.
std::optional<std::string> CurveAcrossHosts(const std::string& profile, const fs::path& run_dir) {
  const TestNetwork network;
  config::RunConfig config = SmallToyRun(kSeed, kSteps, "process");
  config.mutable_dds()->set_profile(profile);
  const AcrossHosts outcome = RunAcrossHosts(network, config, run_dir, /*actors_on_a=*/0);
  if (!outcome.completed) return std::nullopt;
  return outcome.curve;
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

// A free-running run of two actors and `steps` steps, actor 0 beside the replay on host a,
// actor 1 on host b, whose link goes down `down_for` after `down_after` (for good when
// nullopt). Expects the run to complete with every step the replay counts stored exactly once;
// returns the outcome.
AcrossHosts RunWithHostBCutOff(const fs::path& run_dir, std::chrono::seconds down_after,
                               std::optional<std::chrono::seconds> down_for,
                               std::chrono::system_clock::time_point* down_at = nullptr,
                               int64_t steps = 40000) {
  const int64_t kFaultSteps = steps;
  const TestNetwork network;
  config::RunConfig config = SmallToyRun(kSeed, kFaultSteps, "process");
  config.mutable_dds()->set_profile("multihost");
  config.mutable_actor()->set_num_actors(2);
  config.mutable_actor()->set_max_weight_lag(32);
  config.mutable_replay()->set_max_step_lead(256);
  const std::string link = "ip -n " + network.b().netns + " link set " + network.b().interface;
  const auto fault = [&] {
    std::this_thread::sleep_for(down_after);
    EXPECT_EQ(Shell(link + " down"), 0);
    if (down_at) *down_at = std::chrono::system_clock::now();
    std::printf("host b's link down\n");
    if (!down_for) return;
    std::this_thread::sleep_for(*down_for);
    EXPECT_EQ(Shell(link + " up"), 0);
    std::printf("host b's link up again after %lld s\n", static_cast<long long>(down_for->count()));
  };
  AcrossHosts outcome =
      RunAcrossHosts(network, config, run_dir, /*actors_on_a=*/1, fault, !down_for.has_value());
  EXPECT_TRUE(outcome.completed);
  const std::map<std::string, double>& replay = outcome.stats["replay"];
  const std::map<std::string, double>& learner = outcome.stats["learner"];
  auto value = [](const std::map<std::string, double>& values, const char* name) {
    const auto found = values.find(name);
    return found == values.end() ? -1.0 : found->second;
  };
  // Every step collected stored once: the table's rows are the transitions counted, all of
  // the budget, and the learner did every update.
  EXPECT_EQ(value(replay, "inserted_total"), kFaultSteps);
  EXPECT_EQ(value(replay, "rows_inserted"), kFaultSteps);
  EXPECT_EQ(value(replay, "rejected_batches"), 0);
  EXPECT_EQ(value(learner, "updates"), kFaultSteps - 300);
  EXPECT_EQ(value(learner, "rejected_batches"), 0);
  std::printf(
      "replay: %.0f duplicate batches, %.0f after a hole and %.0f beyond a lost actor's credit "
      "refused, %.0f actors lost\n",
      value(replay, "duplicate_batches"), value(replay, "gap_batches"),
      value(replay, stats::kBeyondCreditBatches), value(replay, stats::kActorsLost));
  return outcome;
}

TEST_F(MultiHost, ActorHostCutOffForFiveSecondsLosesNothingAndStoresNothingTwice) {
  TempDir dir("multihost-link-flap");
  const AcrossHosts outcome =
      RunWithHostBCutOff(dir.path() / "run", seconds(4), std::optional<seconds>(seconds(5)));
  // Host b's actor heard the STOP: it was back in the run.
  EXPECT_TRUE(outcome.completed);
  // Five seconds is well within the time after which an actor is declared lost.
  EXPECT_EQ(outcome.stats.at("replay").at(stats::kActorsLost), 0);
  EXPECT_EQ(outcome.stats.at("replay").at(stats::kBeyondCreditBatches), 0);
}

TEST_F(MultiHost, ActorHostBackAfterItsActorWasDeclaredLostRejoinsAndStoresNothingTwice) {
  TempDir dir("multihost-link-back");
  // Long enough a run (about 45 s on the 2-core VM) that actor 1 is back well before its end:
  // a STOP published while it is cut off, or before it has matched the control topic again,
  // never reaches it (it would end 60 s later, taking the replay for lost). 100,000 steps took
  // about 45 s once; with the faster update and pipeline they took 18-25 s, ending the run
  // about 4 s after the link came back, before actor 1 heard the STOP.
  const AcrossHosts outcome =
      RunWithHostBCutOff(dir.path() / "run", seconds(4), std::optional<seconds>(seconds(14)),
                         nullptr, /*steps=*/250000);
  // Declared lost after 10 s, back after 14: it heard the STOP, so it was in the run again,
  // and the checks above found every step stored once (what it took beyond its cut-back
  // credit was refused and taken again from where the replay stood).
  EXPECT_TRUE(outcome.completed);
  EXPECT_EQ(outcome.stats.at("replay").at(stats::kActorsLost), 1);
  const std::string log = ReadFile(dir.path() / "run" / "logs" / "actor-1.log");
  std::printf("actor 1 %s\n", log.find("took back its credit") != std::string::npos
                                  ? "took steps beyond its cut-back credit and started over"
                                  : "had reported every step it took: nothing to start over");
}

// When spdlog stamped the first line of `log` that holds `text` (local time, to the ms).
std::optional<std::chrono::system_clock::time_point> LoggedAt(const fs::path& log,
                                                              const std::string& text) {
  std::istringstream lines(ReadFile(log));
  for (std::string line; std::getline(lines, line);) {
    if (line.find(text) == std::string::npos || line.size() < 25 || line[0] != '[') continue;
    std::tm tm{};
    int millis = 0;
    if (std::sscanf(line.c_str(), "[%d-%d-%d %d:%d:%d.%d]", &tm.tm_year, &tm.tm_mon, &tm.tm_mday,
                    &tm.tm_hour, &tm.tm_min, &tm.tm_sec, &millis) != 7)
      continue;
    tm.tm_year -= 1900;
    tm.tm_mon -= 1;
    tm.tm_isdst = -1;
    return std::chrono::system_clock::from_time_t(std::mktime(&tm)) +
           std::chrono::milliseconds(millis);
  }
  return std::nullopt;
}

TEST_F(MultiHost, ActorHostCutOffForGoodIsDeclaredLostAndTheRunCompletesWithoutIt) {
  TempDir dir("multihost-link-down");
  std::chrono::system_clock::time_point down_at;
  const AcrossHosts outcome =
      RunWithHostBCutOff(dir.path() / "run", seconds(4), std::nullopt, &down_at);
  // Declared lost once silent for 10 s (replay_service.h); without that its unused credit
  // would hold back the end of the budget and the run would never complete.
  EXPECT_EQ(outcome.stats.at("replay").at(stats::kActorsLost), 1);
  auto since_down = [&](std::chrono::system_clock::time_point at) {
    return std::chrono::duration<double>(at - down_at).count();
  };
  const std::optional<std::chrono::system_clock::time_point> declared =
      LoggedAt(dir.path() / "run" / "logs" / "replay.log", "actor/1 silent for 10 s");
  ASSERT_TRUE(declared) << Tail(dir.path() / "run" / "logs" / "replay.log");
  // Silent from the cut on, or from its last stats up to a second before it.
  std::printf("replay: actor 1 declared lost %.1f s after its link went down\n",
              since_down(*declared));
  EXPECT_GE(since_down(*declared), 9.0);
  EXPECT_LE(since_down(*declared), 15.0);
  // And actor 1, which hears no credit any more, takes the replay for lost and ends with that
  // reason rather than waiting for good.
  ASSERT_EQ(outcome.on_b.size(), 1u);
  const AcrossHosts::Ended& actor = outcome.on_b[0];
  ASSERT_TRUE(actor.status) << "actor 1 did not end by itself:\n" << Tail(actor.log);
  EXPECT_NE(*actor.status, 0);
  const std::string log = ReadFile(actor.log);
  EXPECT_NE(log.find("no credit from the replay for 60 s"), std::string::npos) << Tail(actor.log);
  EXPECT_NE(log.find("taken for lost"), std::string::npos) << Tail(actor.log);
  std::printf("actor 1 ended %.1f s after its link went down\n", since_down(actor.at));
  EXPECT_LE(since_down(actor.at), 75.0);
}

}  // namespace
}  // namespace unthrottle::multihost
