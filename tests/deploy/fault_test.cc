// Faults in process mode: the evaluator, the learner and the replay each killed with SIGKILL
// mid-run, and a hung evaluator (SIGSTOP): the launcher restarts the role from its state, the
// run completes, the fault is reported (RunOutcome::faults, faults.txt), and the counters
// prove that nothing was lost or counted twice.

#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <set>
#include <sstream>
#include <thread>

#include "deploy/curve_file.h"
#include "deploy/launcher.h"
#include "tests/deploy/run_test_util.h"

namespace unthrottle::deploy {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using testing::ReadFile;
using testing::SmallToyRun;
using testing::TempDir;

// Long enough that a role killed after the first 700-900 steps still has most of the run
// ahead of it: with the Eigen learner a lockstep toy run takes well over 1000 steps/s, and
// a kill that lands after the learner's last update finds nothing to recover.
constexpr int64_t kSteps = 6000;
constexpr int64_t kLearningStarts = 300;

// Runs `options` on a thread; once `steps` were collected, sends `signal` to the role process
// `executable`. Returns the outcome.
RunOutcome RunAndSignal(LaunchOptions options, const std::string& executable, int signal,
                        uint64_t steps) {
  std::atomic<uint64_t> collected{0};
  options.on_progress = [&](const RunProgress& progress) { collected = progress.env_steps; };
  RunOutcome outcome;
  std::exception_ptr error;
  std::thread run([&] {
    try {
      outcome = LaunchRun(options);
    } catch (...) {
      error = std::current_exception();
    }
  });
  const auto deadline = Clock::now() + std::chrono::seconds(120);
  pid_t victim = -1;
  while (Clock::now() < deadline && !error) {
    if (collected >= steps && (victim = testing::FindRole(options.run_dir, executable)) > 0) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  EXPECT_GT(victim, 0) << "no " << executable << " process found for " << options.run_dir;
  if (victim > 0) kill(victim, signal);
  run.join();
  if (error) std::rethrow_exception(error);
  return outcome;
}

// The evaluation steps every run of kSteps has (eval_every 400), each exactly once.
void ExpectFullCurve(const fs::path& run_dir) {
  std::multiset<std::pair<uint64_t, bool>> steps;
  for (const msg::EvalResult& row : ReadCurve(run_dir / "curve.csv").rows)
    steps.insert({row.env_step(), row.final()});
  std::multiset<std::pair<uint64_t, bool>> expected;
  for (uint64_t step = 400; step < kSteps; step += 400) expected.insert({step, false});
  expected.insert({kSteps, true});
  EXPECT_EQ(steps, expected) << ReadFile(run_dir / "curve.csv");
}

void ExpectOneFault(const RunOutcome& outcome, const std::string& role,
                    const std::string& action_part) {
  ASSERT_FALSE(outcome.faults.empty()) << "no fault recorded";
  EXPECT_EQ(outcome.faults.front().role, role);
  EXPECT_NE(outcome.faults.front().action.find(action_part), std::string::npos)
      << FormatFault(outcome.faults.front());
  for (const FaultEvent& fault : outcome.faults) EXPECT_EQ(fault.role, role) << FormatFault(fault);
  const std::string faults = ReadFile(outcome.run_dir / "faults.txt");
  EXPECT_NE(faults.find(role + ": "), std::string::npos) << faults;
}

double Stat(const RunOutcome& outcome, const std::string& sender, const std::string& name) {
  const auto found = outcome.final_stats.find(sender);
  if (found == outcome.final_stats.end()) return -1;
  const auto value = found->second.values().find(name);
  return value == found->second.values().end() ? -1 : value->second;
}

void ExpectCompleteCounts(const RunOutcome& outcome) {
  EXPECT_EQ(Stat(outcome, "replay", "inserted_total"), kSteps);
  // Holes (batches sent while the replay was away, sent again later) are counted apart.
  EXPECT_EQ(Stat(outcome, "replay", "rejected_batches"), 0);
  EXPECT_EQ(Stat(outcome, "learner", "updates"), kSteps - kLearningStarts);
  EXPECT_EQ(Stat(outcome, "learner", "rejected_batches"), 0);
}

LaunchOptions ProcessRun(const TempDir& dir, uint64_t seed) {
  LaunchOptions options;
  options.config = SmallToyRun(seed, kSteps, "process");
  options.run_dir = dir.path() / "run";
  return options;
}

TEST(Faults, KilledEvaluatorIsRestartedAndEveryEvaluationIsOnTheCurveOnce) {
  TempDir dir("fault-evaluator");
  const RunOutcome outcome =
      RunAndSignal(ProcessRun(dir, /*seed=*/11), "unthrottle-evaluator", SIGKILL, 700);
  ASSERT_TRUE(outcome.completed);
  ExpectOneFault(outcome, "evaluator", "restarted after");
  EXPECT_EQ(outcome.faults.front().what.rfind("was killed by signal 9", 0), 0u);
  ExpectFullCurve(outcome.run_dir);
  ExpectCompleteCounts(outcome);
}

TEST(Faults, KilledLearnerRestartsFromItsCheckpointAndTheRunCompletes) {
  TempDir dir("fault-learner");
  LaunchOptions options = ProcessRun(dir, /*seed=*/12);
  options.config.mutable_sac()->set_checkpoint_every(100);
  const RunOutcome outcome = RunAndSignal(options, "unthrottle-learner", SIGKILL, 900);
  ASSERT_TRUE(outcome.completed);
  ExpectOneFault(outcome, "learner", "restarted from learner-");
  ExpectFullCurve(outcome.run_dir);
  ExpectCompleteCounts(outcome);
}

TEST(Faults, KilledReplayIsRestartedFromItsSnapshotAndNoAcknowledgedTransitionIsLost) {
  TempDir dir("fault-replay");
  LaunchOptions options = ProcessRun(dir, /*seed=*/13);
  options.config.mutable_replay()->set_snapshot_every_s(0.5);
  const RunOutcome outcome = RunAndSignal(options, "unthrottle-replay", SIGKILL, 900);
  ASSERT_TRUE(outcome.completed);
  ExpectOneFault(outcome, "replay", "restarted from snapshot-");
  ExpectFullCurve(outcome.run_dir);
  ExpectCompleteCounts(outcome);
  // The actor sent again what the snapshot lacked instead of collecting anew: every
  // transition it took is in the table once.
  EXPECT_EQ(Stat(outcome, "actor/0", "started_over"), 0);
  EXPECT_EQ(Stat(outcome, "actor/0", "actor_steps"), kSteps);
  EXPECT_EQ(Stat(outcome, "replay", "rows_inserted"), kSteps);
}

TEST(Faults, HungEvaluatorIsKilledAfterItsStatsStopAndRestarted) {
  TempDir dir("fault-hung");
  LaunchOptions options = ProcessRun(dir, /*seed=*/14);
  options.heartbeat_timeout_s = 4;
  const RunOutcome outcome = RunAndSignal(options, "unthrottle-evaluator", SIGSTOP, 700);
  ASSERT_TRUE(outcome.completed);
  ExpectOneFault(outcome, "evaluator", "killed (taken for hung)");
  ExpectFullCurve(outcome.run_dir);
}

}  // namespace
}  // namespace unthrottle::deploy
