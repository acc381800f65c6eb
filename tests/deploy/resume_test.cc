// Resume: a lockstep run suspended partway and continued with `resume` computes exactly what
// the run never stopped computes (curve.csv byte for byte, the learner's final parameters):
// suspended by the launcher's interrupt (embedded), by SIGTERM to every role process, and by
// Ctrl-C to `unthrottle run` then `unthrottle run --resume`; and on "drive", which cannot save
// its episodes and whose blame windows hold transitions back at the cut. And --resume refuses
// what it cannot continue.

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <functional>
#include <set>
#include <thread>

#include "actors/actor_state_file.h"
#include "common/run_config.h"
#include "common/this_binary.h"
#include "deploy/curve_file.h"
#include "deploy/launcher.h"
#include "learner/checkpoint_file.h"
#include "tests/deploy/run_test_util.h"

namespace unthrottle::deploy {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using testing::ReadFile;
using testing::SmallToyRun;
using testing::TempDir;

constexpr uint64_t kSeed = 7;
constexpr int64_t kSteps = 1500;  // evaluations at 400, 800, 1200 and the final 1500

ckpt::Checkpoint FinalCheckpoint(const fs::path& run_dir) {
  const std::optional<fs::path> newest = learner::NewestCheckpoint(run_dir);
  if (!newest) throw std::runtime_error("no checkpoint in " + run_dir.string());
  return learner::ReadCheckpointFile(*newest);
}

void ExpectSameParameters(const ckpt::Checkpoint& a, const ckpt::Checkpoint& b) {
  ASSERT_EQ(a.parameters_size(), b.parameters_size());
  for (int i = 0; i < a.parameters_size(); ++i)
    EXPECT_EQ(a.parameters(i).SerializeAsString(), b.parameters(i).SerializeAsString())
        << "parameter " << a.parameters(i).name() << " differs";
  EXPECT_EQ(a.log_alpha(), b.log_alpha());
  EXPECT_EQ(a.updates(), b.updates());
  EXPECT_EQ(a.rng_state(), b.rng_state());
}

// The run never stopped, once for every test here.
struct Reference {
  std::string curve_csv;
  ckpt::Checkpoint checkpoint;
};
const Reference& Uninterrupted() {
  static TempDir* dir = new TempDir("resume-reference");
  static const Reference* reference = [] {
    LaunchOptions options;
    options.config = SmallToyRun(kSeed, kSteps, "embedded");
    options.run_dir = dir->path() / "run";
    const RunOutcome outcome = LaunchRun(options);
    if (!outcome.completed) throw std::runtime_error("the reference run did not complete");
    return new Reference{ReadFile(options.run_dir / "curve.csv"), FinalCheckpoint(options.run_dir)};
  }();
  return *reference;
}

// Resumes the run in `run_dir` to completion and compares it with the reference.
void ResumeAndCompare(const fs::path& run_dir, const std::string& mode) {
  LaunchOptions options;
  options.resume = true;
  options.run_dir = run_dir;
  const RunOutcome resumed = LaunchRun(options);
  ASSERT_TRUE(resumed.completed);
  EXPECT_TRUE(resumed.faults.empty());
  ASSERT_EQ(resumed.curve.size(), 4u) << "the earlier evaluations and the new ones";
  EXPECT_TRUE(resumed.curve.back().final());
  EXPECT_EQ(ReadFile(run_dir / "curve.csv"), Uninterrupted().curve_csv) << mode;
  ExpectSameParameters(FinalCheckpoint(run_dir), Uninterrupted().checkpoint);
  EXPECT_NE(ReadFile(run_dir / "run_info.txt").find("resumed: "), std::string::npos);
}

// The suspended run's state: a cut after the evaluation at 800 and before the one at 1200.
void ExpectCut(const RunOutcome& outcome) {
  EXPECT_FALSE(outcome.completed);
  ASSERT_TRUE(outcome.suspended);
  EXPECT_GE(outcome.cut_update, 800u - 300u);
  EXPECT_LT(outcome.cut_update, 1200u - 300u);
  EXPECT_TRUE(fs::exists(outcome.run_dir / "actor_state" / "actor-0.state"));
  EXPECT_TRUE(fs::exists(outcome.run_dir / "checkpoints" /
                         ("learner-" + std::to_string(outcome.cut_update) + ".ckpt")));
  EXPECT_FALSE(fs::is_empty(outcome.run_dir / "replay_snapshots"));
}

TEST(Resume, EmbeddedLockstepRunInterruptedAndResumedIsBitIdentical) {
  Uninterrupted();
  TempDir dir("resume-embedded");
  std::atomic<bool> interrupt{false};
  LaunchOptions options;
  options.config = SmallToyRun(kSeed, kSteps, "embedded");
  options.run_dir = dir.path() / "run";
  options.interrupt = &interrupt;
  options.on_progress = [&](const RunProgress& progress) {
    if (progress.last_eval && progress.last_eval->env_step() >= 800) interrupt = true;
  };
  const RunOutcome suspended = LaunchRun(options);
  ExpectCut(suspended);
  EXPECT_EQ(ReadCurve(options.run_dir / "curve.csv").rows.size(), 2u);
  ResumeAndCompare(options.run_dir, "embedded");
}

TEST(Resume, ProcessLockstepRunWhoseRolesAllGetSigtermResumesBitIdentically) {
  Uninterrupted();
  TempDir dir("resume-sigterm");
  LaunchOptions options;
  options.config = SmallToyRun(kSeed, kSteps, "process");
  options.run_dir = dir.path() / "run";
  std::atomic<bool> past_800{false};
  options.on_progress = [&](const RunProgress& progress) {
    if (progress.last_eval && progress.last_eval->env_step() >= 800) past_800 = true;
  };
  RunOutcome suspended;
  std::thread run([&] { suspended = LaunchRun(options); });
  const auto deadline = Clock::now() + std::chrono::seconds(120);
  while (!past_800 && Clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  // A signal to every role at once, as a shutdown or `kill` of the whole run would send.
  int signalled = 0;
  for (const char* role :
       {"unthrottle-replay", "unthrottle-learner", "unthrottle-evaluator", "unthrottle-actor"}) {
    const pid_t pid = testing::FindRole(options.run_dir, role);
    if (pid > 0 && kill(pid, SIGTERM) == 0) ++signalled;
  }
  run.join();
  ASSERT_EQ(signalled, 4);
  ExpectCut(suspended);
  EXPECT_TRUE(suspended.faults.empty());
  ResumeAndCompare(options.run_dir, "process, SIGTERM");
}

// Runs `args` with stdout and stderr into `log`; returns the pid.
pid_t Spawn(const std::vector<std::string>& args, const fs::path& log) {
  const pid_t pid = fork();
  if (pid == 0) {
    if (FILE* out = std::freopen(log.c_str(), "a", stdout)) dup2(fileno(out), STDERR_FILENO);
    std::vector<char*> argv;
    for (const std::string& arg : args) argv.push_back(const_cast<char*>(arg.c_str()));
    argv.push_back(nullptr);
    execv(argv[0], argv.data());
    _exit(127);
  }
  return pid;
}

int Wait(pid_t pid) {
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

TEST(Resume, CtrlCToTheRunCommandSuspendsAndRunResumeFinishesBitIdentically) {
  Uninterrupted();
  TempDir dir("resume-cli");
  const fs::path cli = ThisBinaryDir() / "unthrottle";
  const fs::path config = dir.path() / "toy.txtpb";
  {
    std::ofstream out(config);
    out << FormatRunConfig(SmallToyRun(kSeed, kSteps, "process"));
  }
  const fs::path run_dir = dir.path() / "run";
  const fs::path log = dir.path() / "cli.log";
  const pid_t run =
      Spawn({cli.string(), "run", "--config", config.string(), "--run-dir", run_dir.string()}, log);
  const auto deadline = Clock::now() + std::chrono::seconds(120);
  while (ReadCurve(run_dir / "curve.csv").rows.size() < 2 && Clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  ASSERT_EQ(kill(run, SIGINT), 0);
  EXPECT_EQ(Wait(run), 130) << ReadFile(log);
  EXPECT_NE(ReadFile(log).find("unthrottle run --resume " + run_dir.string()), std::string::npos)
      << ReadFile(log);

  const pid_t resumed = Spawn({cli.string(), "run", "--resume", run_dir.string()}, log);
  EXPECT_EQ(Wait(resumed), 0) << ReadFile(log);
  EXPECT_EQ(ReadFile(run_dir / "curve.csv"), Uninterrupted().curve_csv) << ReadFile(log);
  ExpectSameParameters(FinalCheckpoint(run_dir), Uninterrupted().checkpoint);
}

TEST(Resume, RunKilledOutrightResumesFromItsNewestStateAndCompletes) {
  TempDir dir("resume-killed");
  const fs::path cli = ThisBinaryDir() / "unthrottle";
  config::RunConfig run_config = SmallToyRun(kSeed, kSteps, "process");
  run_config.mutable_sac()->set_checkpoint_every(100);
  run_config.mutable_replay()->set_snapshot_every_s(0.5);
  const fs::path config = dir.path() / "toy.txtpb";
  std::ofstream(config) << FormatRunConfig(run_config);
  const fs::path run_dir = dir.path() / "run";
  const fs::path log = dir.path() / "cli.log";
  const pid_t run =
      Spawn({cli.string(), "run", "--config", config.string(), "--run-dir", run_dir.string()}, log);
  const auto deadline = Clock::now() + std::chrono::seconds(120);
  while (ReadCurve(run_dir / "curve.csv").rows.size() < 2 && Clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  // Every process of the run at once, with no chance to save anything.
  for (const char* role :
       {"unthrottle-replay", "unthrottle-learner", "unthrottle-evaluator", "unthrottle-actor"})
    if (const pid_t pid = testing::FindRole(run_dir, role); pid > 0) kill(pid, SIGKILL);
  kill(run, SIGKILL);
  Wait(run);

  const pid_t resumed = Spawn({cli.string(), "run", "--resume", run_dir.string()}, log);
  EXPECT_EQ(Wait(resumed), 0) << ReadFile(log);
  std::multiset<std::pair<uint64_t, bool>> steps;
  for (const msg::EvalResult& row : ReadCurve(run_dir / "curve.csv").rows)
    steps.insert({row.env_step(), row.final()});
  const std::multiset<std::pair<uint64_t, bool>> expected = {
      {400, false}, {800, false}, {1200, false}, {1500, true}};
  EXPECT_EQ(steps, expected) << ReadFile(run_dir / "curve.csv") << ReadFile(log);
  EXPECT_EQ(FinalCheckpoint(run_dir).request_index(), uint64_t{kSteps - 300});
}

// A lockstep drive run small enough for a test (as DriveLockstep's, tests/tools): episodes of
// at most 250 steps, so that the cut soon after the evaluation at 300 falls inside the second
// episode; evaluations at 300, 600 and the final 900.
config::RunConfig SmallDriveRun() {
  config::RunConfig config;
  config.set_seed(5);
  config.set_total_steps(900);
  config.set_mode("embedded");
  config.mutable_env()->set_name("drive");
  config.mutable_env()->mutable_drive()->set_eval_num_scenarios(2);
  config.mutable_env()->mutable_drive()->set_horizon(250);
  config.mutable_replay()->set_learning_starts(150);
  config.mutable_eval()->set_eval_every(300);
  config.mutable_sac()->add_hidden(32);
  config.mutable_sac()->add_hidden(32);
  config.mutable_sac()->set_batch_size(64);
  config.mutable_sac()->set_bypass_off(false);
  return config;
}

// "drive" has no Env::SaveState: the resumed actor simulates its running episode again from
// the episode's seed and the saved actions, and its blame windows hold what they held at the
// cut, so the resumed run sends every transition when and with the blame the uninterrupted
// one does.
TEST(Resume, DriveRunCutMidEpisodeWithTransitionsHeldResumesBitIdentically) {
  TempDir dir("resume-drive");
  LaunchOptions reference;
  reference.config = SmallDriveRun();
  reference.run_dir = dir.path() / "uninterrupted";
  ASSERT_TRUE(LaunchRun(reference).completed);

  std::atomic<bool> interrupt{false};
  LaunchOptions options;
  options.config = SmallDriveRun();
  options.run_dir = dir.path() / "run";
  options.interrupt = &interrupt;
  options.on_progress = [&](const RunProgress& progress) {
    if (progress.last_eval && progress.last_eval->env_step() >= 300) interrupt = true;
  };
  const RunOutcome suspended = LaunchRun(options);
  ASSERT_TRUE(suspended.suspended);
  const std::optional<actors::state::ActorState> saved =
      actors::ReadActorState(options.run_dir / "actor_state" / "actor-0.state");
  ASSERT_TRUE(saved.has_value());
  ASSERT_EQ(saved->envs_size(), 1);
  const actors::state::EnvSlot& slot = saved->envs(0);
  ASSERT_GT(slot.step_in_episode(), 0u) << "cut between episodes: nothing to simulate again";
  EXPECT_TRUE(slot.has_episode());
  EXPECT_EQ(slot.episode().actions_size(), static_cast<int>(slot.step_in_episode()) * 2);
  EXPECT_GT(slot.held().count(), 0u) << "the blame window held nothing at the cut";
  EXPECT_EQ(saved->sent() + slot.held().count(), saved->steps());

  LaunchOptions resume;
  resume.resume = true;
  resume.run_dir = options.run_dir;
  const RunOutcome resumed = LaunchRun(resume);
  ASSERT_TRUE(resumed.completed);
  EXPECT_TRUE(resumed.faults.empty());
  const std::string curve = ReadFile(reference.run_dir / "curve.csv");
  EXPECT_EQ(std::count(curve.begin(), curve.end(), '\n'), 1 + 3) << curve;
  EXPECT_EQ(ReadFile(options.run_dir / "curve.csv"), curve);
  ExpectSameParameters(FinalCheckpoint(options.run_dir), FinalCheckpoint(reference.run_dir));
}

TEST(Resume, RefusesAFinishedRunAndAFolderWithoutARun) {
  TempDir dir("resume-refuse");
  LaunchOptions options;
  options.config = SmallToyRun(kSeed, /*steps=*/400, "embedded");
  options.run_dir = dir.path() / "finished";
  ASSERT_TRUE(LaunchRun(options).completed);
  LaunchOptions resume;
  resume.resume = true;
  resume.run_dir = options.run_dir;
  try {
    LaunchRun(resume);
    ADD_FAILURE() << "resumed a finished run";
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find("is complete"), std::string::npos) << error.what();
  }
  resume.run_dir = dir.path() / "nothing";
  fs::create_directories(resume.run_dir);
  try {
    LaunchRun(resume);
    ADD_FAILURE() << "resumed a folder without a run";
  } catch (const ConfigError& error) {
    EXPECT_NE(std::string(error.what()).find("no run to resume"), std::string::npos)
        << error.what();
  }
}

}  // namespace
}  // namespace unthrottle::deploy
