// Serial mode (deploy/serial_host.h) is the single loop that lockstep promises to equal: the
// same config gives, serial and embedded (over DDS, every role a thread), bit-identical
// curve.csv, replay contents and final learner parameters, and the learner's and the actor's
// stats under the same keys, for each toy arm, Pendulum and a short drive run; a serial run
// is one thread; settings that are not lockstep are refused.

#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <thread>

#include "common/child_process.h"
#include "common/role_name.h"
#include "common/run_config.h"
#include "common/run_participant.h"
#include "common/this_binary.h"
#include "deploy/launcher.h"
#include "deploy/run_folder.h"
#include "deploy/serial_host.h"
#include "learner/checkpoint_file.h"
#include "proto/wire/pubsub.h"
#include "proto/wire/topics.h"
#include "replay/snapshot.h"
#include "tests/deploy/finished_run.h"
#include "tests/deploy/run_test_util.h"

namespace unthrottle::deploy {
namespace {

namespace fs = std::filesystem;
using testing::CollectFinished;
using testing::ExpectSameParameters;
using testing::Finished;
using testing::ReadFile;
using testing::SmallDriveRun;
using testing::SmallToyRun;
using testing::TempDir;

// An embedded lockstep run; once its final evaluation is in (the replay then holds every
// transition and has served every request), the replay is asked for a snapshot, which is
// loaded into `replay`.
Finished RunEmbedded(config::RunConfig config, const fs::path& dir,
                     std::optional<replay::ReplayCore>& replay) {
  config.set_mode("embedded");
  config.set_run_id("serial-test-embedded-" + std::to_string(::getpid()));
  wire::Participant participant(RunParticipant(config, "test"));
  wire::Publisher<msg::Control> control(participant, wire::kControlTopic);
  LaunchOptions options;
  options.config = config;
  options.run_dir = dir;
  bool asked = false;
  // Called on the launcher's thread: it stops the roles only after this returns.
  options.on_progress = [&](const RunProgress& progress) {
    if (asked || !progress.last_eval || !progress.last_eval->final()) return;
    asked = true;
    msg::Control snapshot;
    snapshot.set_command(msg::Control::COMMAND_SNAPSHOT);
    snapshot.set_reason("test: the replay's contents at the end");
    control.Publish(snapshot);
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (replay::CompleteSnapshots(replay::SnapshotsDir(dir)).empty() &&
           std::chrono::steady_clock::now() < deadline)
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
  };
  Finished finished = CollectFinished(LaunchRun(options), dir);
  const std::vector<fs::path> snapshots = replay::CompleteSnapshots(replay::SnapshotsDir(dir));
  if (!snapshots.empty())
    replay.emplace(replay::LoadSnapshot(snapshots.front(), LoadRunConfig(dir / "config.txtpb")));
  return finished;
}

// What LaunchRun does for mode "serial", keeping the SerialRun to look into.
struct Serial {
  std::unique_ptr<SerialRun> run;
  Finished finished;
};

Serial RunSerial(config::RunConfig config, const fs::path& dir) {
  config.set_mode("serial");
  config.set_run_id("serial-test-serial-" + std::to_string(::getpid()));
  config::RunConfig resolved = ResolveRunConfig(config);
  const std::string threads = ResolveLearnerThreads(resolved, /*parallel_runs=*/1);
  PrepareRunFolder(resolved, dir, threads);
  auto run = std::make_unique<SerialRun>(resolved, dir);
  RunOutcome outcome = run->Run();
  return Serial{std::move(run), CollectFinished(std::move(outcome), dir)};
}

// Rows, ring cursor, sampler stream and the rate limiter's counts (not its wait counters,
// which count when a message happened to arrive, nor the batch counters: the roles' actor
// also flushes on a clock, actor.flush_ms).
void ExpectSameReplay(const replay::ReplayCore& a, const replay::ReplayCore& b) {
  const replay::Table& ta = a.table();
  const replay::Table& tb = b.table();
  ASSERT_EQ(ta.size(), tb.size());
  EXPECT_EQ(ta.cursor().next, tb.cursor().next);
  EXPECT_EQ(ta.cursor().rows_inserted, tb.cursor().rows_inserted);
  const Rng::State sa = ta.sampler_state(), sb = tb.sampler_state();
  EXPECT_EQ(0, std::memcmp(sa.words, sb.words, sizeof(sa.words))) << "sampler streams differ";
  EXPECT_EQ(sa.has_spare, sb.has_spare);
  const std::vector<replay::ColumnView> ca = ta.Columns(), cb = tb.Columns();
  ASSERT_EQ(ca.size(), cb.size());
  for (size_t c = 0; c < ca.size(); ++c) {
    ASSERT_EQ(ca[c].name, cb[c].name);
    ASSERT_EQ(ca[c].row_bytes, cb[c].row_bytes);
    for (uint64_t row = 0; row < ta.size(); ++row) {
      const size_t at = row * ca[c].row_bytes;
      if (std::memcmp(ca[c].data + at, cb[c].data + at, ca[c].row_bytes) != 0) {
        ADD_FAILURE() << "column " << ca[c].name << " differs first at row " << row;
        break;
      }
    }
  }
  const replay::RateLimiter& la = a.limiter();
  const replay::RateLimiter& lb = b.limiter();
  EXPECT_EQ(la.inserted_total(), lb.inserted_total());
  EXPECT_EQ(la.collected_total(), lb.collected_total());
  EXPECT_EQ(la.served(), lb.served());
  EXPECT_EQ(la.actor_credit(0), lb.actor_credit(0));
}

// The keys of each sender's stats in <run_dir>/stats.jsonl, over the whole run: which keys one
// message carries depends on the interval (the learner's diagnostics need an update in it),
// which ones a run carries does not.
std::map<std::string, std::set<std::string>> StatsKeys(const fs::path& run_dir) {
  std::map<std::string, std::set<std::string>> keys;
  std::istringstream lines(ReadFile(run_dir / "stats.jsonl"));
  for (std::string line; std::getline(lines, line);) {
    google::protobuf::Struct object;
    if (!google::protobuf::util::JsonStringToMessage(line, &object).ok()) {
      ADD_FAILURE() << "not a stats line: " << line;
      continue;
    }
    const auto& fields = object.fields();
    std::set<std::string>& sender = keys[fields.at("sender").string_value()];
    const auto& values = fields.at("stats").struct_value().fields().at("values");
    for (const auto& [key, value] : values.struct_value().fields()) sender.insert(key);
  }
  return keys;
}

struct Case {
  std::string name;
  config::RunConfig config;
  size_t curve_rows;
};

void PrintTo(const Case& c, std::ostream* out) { *out << c.name; }

config::RunConfig ToyArm(bool bypass, double a_on, double delta) {
  config::RunConfig config = SmallToyRun(/*seed=*/5, /*steps=*/1000, "serial");
  config.mutable_sac()->set_bypass_off(!bypass);
  config.mutable_sac()->set_a_on(a_on);
  config.mutable_sac()->set_delta(delta);
  return config;
}

std::vector<Case> Cases() {
  std::vector<Case> cases;
  // 400, 800 and the final 1000.
  cases.push_back({"toy_baseline", ToyArm(/*bypass=*/false, 0.9, 0.001), 3});
  cases.push_back({"toy_gated", ToyArm(/*bypass=*/true, 0.9, 0.001), 3});
  // Evaluations at 0 and at learning_starts too, and a periodic checkpoint.
  config::RunConfig ungated = ToyArm(/*bypass=*/true, 0.0, 0.0);
  ungated.mutable_eval()->set_eval_every(300);
  ungated.mutable_eval()->set_eval_at_start(true);
  ungated.mutable_sac()->set_checkpoint_every(250);
  cases.push_back({"toy_ungated", ungated, 5});

  // Two environments (warm-up steps both at once), and the reference backend.
  config::RunConfig two_envs = ToyArm(/*bypass=*/true, 0.9, 0.001);
  two_envs.mutable_actor()->set_envs_per_actor(2);
  cases.push_back({"toy_two_envs", two_envs, 3});
  config::RunConfig torch = ToyArm(/*bypass=*/true, 0.9, 0.001);
  torch.set_total_steps(700);
  torch.mutable_sac()->set_backend("torch");
  // 400 and the final 700.
  cases.push_back({"toy_torch", torch, 2});

  config::RunConfig pendulum = SmallToyRun(/*seed=*/2, /*steps=*/800, "serial");
  pendulum.mutable_env()->set_name("pendulum");
  cases.push_back({"pendulum", pendulum, 2});

  // Blame windows hold transitions back: the rows are stored out of step order.
  config::RunConfig drive = SmallDriveRun(/*steps=*/700, /*eval_every=*/500, /*width=*/32);
  drive.mutable_replay()->set_capacity(10000);
  drive.mutable_sac()->set_batch_size(64);
  cases.push_back({"drive", drive, 2});
  return cases;
}

class SerialMatchesEmbedded : public ::testing::TestWithParam<Case> {};

TEST_P(SerialMatchesEmbedded, CurveReplayAndParametersAreBitIdentical) {
  const Case& c = GetParam();
  TempDir dir("serial-" + c.name);
  std::optional<replay::ReplayCore> embedded_replay;
  const Finished embedded = RunEmbedded(c.config, dir.path() / "embedded", embedded_replay);
  const Serial serial = RunSerial(c.config, dir.path() / "serial");
  ASSERT_TRUE(embedded.outcome.completed);
  ASSERT_TRUE(serial.finished.outcome.completed);
  ASSERT_EQ(serial.finished.outcome.curve.size(), c.curve_rows);
  EXPECT_FALSE(serial.finished.curve_csv.empty());
  EXPECT_EQ(serial.finished.curve_csv, embedded.curve_csv);
  // Each evaluation is of the policy that collects its step: max(0, s - ls) updates.
  const uint64_t ls = static_cast<uint64_t>(c.config.replay().learning_starts());
  for (const msg::EvalResult& row : serial.finished.outcome.curve)
    if (!row.final())
      EXPECT_EQ(row.update(), row.env_step() > ls ? row.env_step() - ls : 0)
          << "evaluation at step " << row.env_step();
  EXPECT_EQ(serial.finished.checkpoint.updates(),
            static_cast<uint64_t>(c.config.total_steps() - c.config.replay().learning_starts()));
  ExpectSameParameters(serial.finished.checkpoint, embedded.checkpoint);
  ASSERT_TRUE(embedded_replay.has_value()) << "the embedded replay wrote no snapshot";
  // The snapshot is of the end: every step collected, every request served.
  EXPECT_EQ(embedded_replay->limiter().collected_total(),
            static_cast<uint64_t>(c.config.total_steps()));
  EXPECT_EQ(embedded_replay->limiter().served(), serial.finished.checkpoint.updates());
  ExpectSameReplay(serial.run->replay(), *embedded_replay);
  // The monitor decodes stats per role: serial's learner and actor carry the roles' keys.
  std::map<std::string, std::set<std::string>> serial_keys = StatsKeys(dir.path() / "serial");
  std::map<std::string, std::set<std::string>> embedded_keys = StatsKeys(dir.path() / "embedded");
  for (const std::string& role : {RoleName::Learner().str(), RoleName::Actor(0).str()}) {
    EXPECT_FALSE(serial_keys[role].empty()) << "no stats of " << role << " in the serial run";
    EXPECT_EQ(serial_keys[role], embedded_keys[role]) << role;
  }
}

INSTANTIATE_TEST_SUITE_P(Lockstep, SerialMatchesEmbedded, ::testing::ValuesIn(Cases()),
                         [](const ::testing::TestParamInfo<Case>& info) {
                           return info.param.name;
                         });

// docs/serial_mode.md: in lockstep the transition of step t (0-based) was collected with the
// policy of update max(0, t - ls), and update k sampled from the ls + k rows of steps
// 0 .. ls + k - 1 (the toy holds nothing back, so row t is step t).
TEST(SerialMode, StepTIsCollectedWithThePolicyOfUpdateTMinusLearningStarts) {
  TempDir dir("serial-versions");
  const config::RunConfig config = SmallToyRun(/*seed=*/1, /*steps=*/600, "serial");
  const Serial serial = RunSerial(config, dir.path());
  const replay::Table& table = serial.run->replay().table();
  const int64_t ls = config.replay().learning_starts();
  ASSERT_EQ(table.size(), 600u);
  bool found = false;
  for (const replay::ColumnView& column : table.Columns()) {
    if (column.name == "policy_version") {
      found = true;
      for (int64_t t = 0; t < 600; ++t) {
        uint64_t version = 0;
        std::memcpy(&version, column.data + t * column.row_bytes, sizeof(version));
        ASSERT_EQ(version, static_cast<uint64_t>(std::max<int64_t>(0, t - ls))) << "step " << t;
      }
    }
  }
  EXPECT_TRUE(found) << "the table has no policy_version column";
  // Update k's batch reported ls + k steps collected: the last one, T.
  EXPECT_EQ(serial.run->learner().env_steps(), 600u);
  EXPECT_EQ(serial.run->replay().limiter().served(), 300u);
}

// A debugger sees one thread: `unthrottle run --set mode="serial"` as a child process, its
// /proc/<pid>/task counted over and over from its start to its last line ("run complete").
// The Eigen backend loads no LibTorch, so not even start-up has a second thread (with the torch
// backend, LibTorch's OpenBLAS starts a pool of its own when it loads, which the run ends).
TEST(SerialMode, ARunIsOneThread) {
  TempDir dir("serial-thread");
  const fs::path cli = ThisBinaryDir() / "unthrottle";
  ChildProcess child({cli.string(), "run", "--run-dir", (dir.path() / "run").string(), "--set",
                      "mode=\"serial\"", "--set", "total_steps=6000", "--set",
                      "replay.learning_starts=300", "--set", "eval.eval_every=500", "--set",
                      "sac.hidden=[32, 32]", "--set", "sac.batch_size=64"});
  const pid_t pid = child.pid();
  ASSERT_GT(pid, 0);
  const fs::path tasks = fs::path("/proc") / std::to_string(pid) / "task";
  bool running = false, complete = false;
  size_t most = 0, samples = 0;
  std::optional<int> status;
  while (!(status = child.Wait(std::chrono::milliseconds(0)))) {
    if (std::optional<std::string> line = child.ReadLine(std::chrono::milliseconds(2))) {
      if (line->rfind("[run] steps", 0) == 0) running = true;
      if (line->rfind("run complete", 0) == 0) complete = true;
    }
    if (complete) continue;
    std::error_code error;
    size_t threads = 0;
    for (auto it = fs::directory_iterator(tasks, error); !error && it != fs::directory_iterator();
         it.increment(error))
      ++threads;
    if (error) continue;
    most = std::max(most, threads);
    ++samples;
  }
  EXPECT_EQ(*status, 0);
  EXPECT_TRUE(running) << "no progress line from the run's loop";
  EXPECT_GT(samples, 20u) << "too few counts while the process ran";
  EXPECT_EQ(most, 1u);
  // The run went through the launcher's serial dispatch and finished.
  EXPECT_NE(ReadFile(dir.path() / "run" / "curve.csv").find("\n6000,"), std::string::npos);
  EXPECT_NE(ReadFile(dir.path() / "run" / "run_info.txt").find("serial mode runs on one thread"),
            std::string::npos);
}

// Through the launcher: an interrupt ends a serial run with the learner's checkpoint of the
// updates done, neither completed nor suspended, and --resume refuses the folder.
TEST(SerialMode, InterruptEndsTheRunWithACheckpointAndResumeRefusesIt) {
  TempDir dir("serial-interrupt");
  std::atomic<bool> interrupt{false};
  LaunchOptions options;
  options.config = SmallToyRun(/*seed=*/1, /*steps=*/5000, "serial");
  options.run_dir = dir.path();
  options.interrupt = &interrupt;
  options.on_progress = [&](const RunProgress& progress) {
    if (progress.last_eval) interrupt = true;
  };
  const RunOutcome outcome = LaunchRun(options);
  EXPECT_FALSE(outcome.completed);
  EXPECT_FALSE(outcome.suspended);
  ASSERT_EQ(outcome.curve.size(), 1u);
  EXPECT_EQ(outcome.curve[0].env_step(), 400u);
  const std::optional<fs::path> checkpoint = learner::NewestCheckpoint(dir.path());
  ASSERT_TRUE(checkpoint.has_value());
  // Interrupted in the pass that evaluated step 400 (after update 100).
  EXPECT_EQ(learner::ReadCheckpointFile(*checkpoint).updates(), 100u);

  LaunchOptions resume;
  resume.resume = true;
  resume.run_dir = dir.path();
  try {
    LaunchRun(resume);
    ADD_FAILURE() << "a serial run was resumed";
  } catch (const ConfigError& error) {
    EXPECT_NE(std::string(error.what()).find("not resumable"), std::string::npos) << error.what();
  }
}

TEST(SerialMode, RefusesSettingsThatAreNotLockstepNamingTheSetting) {
  const std::vector<std::pair<std::string, std::string>> refused = {
      {"actor.num_actors=2", "actor.num_actors"},
      {"replay.updates_per_step=0.5", "replay.updates_per_step"},
      {"replay.max_step_lead=4", "replay.max_step_lead"},
      {"actor.max_weight_lag=2", "actor.max_weight_lag"}};
  for (const auto& [override_text, field] : refused) {
    config::RunConfig config;
    try {
      ApplyOverrides({"mode=\"serial\"", override_text}, config);
      ADD_FAILURE() << override_text << " was accepted in serial mode";
    } catch (const ConfigError& error) {
      EXPECT_NE(std::string(error.what()).find(field + ": must be"), std::string::npos)
          << error.what();
      EXPECT_NE(std::string(error.what()).find("serial mode"), std::string::npos) << error.what();
    }
    // The same settings are fine in the distributed modes.
    config::RunConfig embedded;
    EXPECT_NO_THROW(ApplyOverrides({override_text}, embedded)) << override_text;
  }
}

}  // namespace
}  // namespace unthrottle::deploy
