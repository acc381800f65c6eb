// Faults in process mode: an actor, the evaluator, the learner and the replay each killed with
// SIGKILL mid-run, and a hung evaluator (SIGSTOP): the launcher restarts the role from its
// state, the run completes, the fault is reported (RunOutcome::faults, faults.txt), and the
// counters prove that nothing was lost or counted twice. A dead actor or evaluator must not
// stall the living roles (deploy/dds/README.md "Leases and dead readers"): their progress after
// the kill is measured from the stats, as a monitor reads them, and printed; so is the time a
// restarted learner or replay takes to bring the updates back to where they were.

#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <sstream>
#include <thread>
#include <vector>

#include "deploy/curve_file.h"
#include "deploy/launcher.h"
#include "proto/wire/pubsub.h"
#include "proto/wire/topics.h"
#include "replay/snapshot.h"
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

// How long a living role may go without progress after another one died: about 1 s is the
// goal, 3 s leaves room for a loaded 2-core machine.
constexpr double kStallBoundS = 3.0;

// How long the updates may stand still after the replay was killed: the launcher's restart
// (about 1 s) and the stats period, with room for a loaded machine. A writer held back by the
// dead replay's reader until its 5-s lease ends (deploy/dds/README.md "Leases and dead
// readers") shows 4-5 s.
constexpr double kReplayRestartStallBoundS = 3.5;

// Every role's stats during a run, with the time each arrived, read as a monitor reads them
// (an observer: it never slows the run).
class StatsWatch {
 public:
  explicit StatsWatch(const std::string& run_id)
      : participant_(Options(run_id)),
        stats_(participant_, wire::kStatsTopic, wire::ReaderKind::kObserver),
        thread_([this] { Watch(); }) {}
  ~StatsWatch() {
    stop_ = true;
    thread_.join();
  }

  // The longest `role`'s value `key` went without growing after `since`: from `since` to its
  // first growth, or between two growths, up to its last (the end of the run is no stall).
  // Stats come about once a second, so a role that never stalls shows about 1 s.
  std::optional<double> LongestStall(const std::string& role, const std::string& key,
                                     Clock::time_point since) const {
    std::lock_guard<std::mutex> lock(mutex_);
    std::optional<double> previous;
    Clock::time_point last_growth = since;
    std::optional<double> longest;
    for (const Sample& sample : samples_) {
      if (sample.role != role) continue;
      const auto value = sample.values.find(key);
      if (value == sample.values.end()) continue;
      const bool grew = previous && value->second > *previous;
      previous = value->second;
      if (sample.at <= since || !grew) continue;
      longest = std::max(longest.value_or(0),
                         std::chrono::duration<double>(sample.at - last_growth).count());
      last_growth = sample.at;
    }
    return longest;
  }

  // Seconds from `since` until `role`'s value `key` first passed the one its last stats
  // before `since` showed (0 when none came before); nullopt when it never did.
  std::optional<double> SecondsToPass(const std::string& role, const std::string& key,
                                      Clock::time_point since) const {
    std::lock_guard<std::mutex> lock(mutex_);
    double before = 0;
    for (const Sample& sample : samples_) {
      if (sample.role != role) continue;
      const auto value = sample.values.find(key);
      if (value == sample.values.end()) continue;
      if (sample.at <= since) {
        before = value->second;
      } else if (value->second > before) {
        return std::chrono::duration<double>(sample.at - since).count();
      }
    }
    return std::nullopt;
  }

 private:
  struct Sample {
    Clock::time_point at;
    std::string role;
    std::map<std::string, double> values;
  };

  static wire::ParticipantOptions Options(const std::string& run_id) {
    wire::ParticipantOptions options;
    options.run_id = run_id;
    options.sender = "test";
    return options;
  }

  void Watch() {
    while (!stop_) {
      auto received = stats_.Take(std::chrono::milliseconds(20));
      if (!received) continue;
      Sample sample{Clock::now(), received->message.role(), {}};
      for (const auto& [key, value] : received->message.values()) sample.values[key] = value;
      std::lock_guard<std::mutex> lock(mutex_);
      samples_.push_back(std::move(sample));
    }
  }

  wire::Participant participant_;
  wire::Subscriber<msg::Stats> stats_;
  mutable std::mutex mutex_;
  std::vector<Sample> samples_;
  std::atomic<bool> stop_{false};
  std::thread thread_;  // last: it starts once the rest exists
};

// Prints the longest `role`'s `key` went without growing after the kill, and returns it (a
// large value when it never grew).
double ReportStallAfterKill(const StatsWatch& watch, const std::string& role,
                            const std::string& key, Clock::time_point killed) {
  const std::optional<double> seconds = watch.LongestStall(role, key, killed);
  if (seconds) {
    std::printf("%s %s: longest time without growth after the kill %.2f s\n", role.c_str(),
                key.c_str(), *seconds);
  } else {
    std::printf("%s %s never grew after the kill\n", role.c_str(), key.c_str());
  }
  return seconds.value_or(1e9);
}

// Prints how long `role`'s `key` took after the kill to pass where it stood, and returns it
// (a large value when it never did).
double ReportProgressAfterKill(const StatsWatch& watch, const std::string& role,
                               const std::string& key, Clock::time_point killed) {
  const std::optional<double> seconds = watch.SecondsToPass(role, key, killed);
  if (seconds) {
    std::printf("%s %s passed its value at the kill %.2f s after it\n", role.c_str(), key.c_str(),
                *seconds);
  } else {
    std::printf("%s %s never passed its value at the kill\n", role.c_str(), key.c_str());
  }
  return seconds.value_or(1e9);
}

// Runs `options` on a thread; once `steps` were collected, sends `signal` to the role process
// `executable` (with `arguments` among its arguments) and sets `signalled_at`. Returns the
// outcome.
// Signals the role once `steps` are collected and `ready` holds.
RunOutcome RunAndSignal(LaunchOptions options, const std::string& executable, int signal,
                        uint64_t steps, Clock::time_point* signalled_at = nullptr,
                        const std::vector<std::string>& arguments = {},
                        const std::function<bool()>& ready = [] { return true; }) {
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
    if (collected >= steps && ready() &&
        (victim = testing::FindRole(options.run_dir, executable, arguments)) > 0)
      break;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  EXPECT_GT(victim, 0) << "no " << executable << " process found for " << options.run_dir;
  if (victim > 0) kill(victim, signal);
  if (signalled_at != nullptr) *signalled_at = Clock::now();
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
  options.config.set_run_id("fault-" + std::to_string(getpid()) + "-" + std::to_string(seed));
  options.run_dir = dir.path() / "run";
  return options;
}

// Two actors that run ahead of the learner (as the user run did): neither waits for
// the other's steps, so one's death shows at once in the other's progress if it stalls.
LaunchOptions FreeRunningProcessRun(const TempDir& dir, uint64_t seed) {
  LaunchOptions options = ProcessRun(dir, seed);
  options.config.mutable_actor()->set_num_actors(2);
  options.config.mutable_actor()->set_max_weight_lag(32);
  options.config.mutable_replay()->set_max_step_lead(256);
  return options;
}

TEST(Faults, KilledActorStallsNeitherTheOtherActorNorTheLearner) {
  TempDir dir("fault-actor");
  const LaunchOptions options = FreeRunningProcessRun(dir, /*seed=*/15);
  StatsWatch watch(options.config.run_id());
  Clock::time_point killed;
  const RunOutcome outcome =
      RunAndSignal(options, "unthrottle-actor", SIGKILL, 1500, &killed, {"--actor-id", "0"});
  ASSERT_TRUE(outcome.completed);
  ExpectOneFault(outcome, "actor/0", "restarted from the replay's credit");
  EXPECT_LT(ReportStallAfterKill(watch, "actor/1", "actor_steps", killed), kStallBoundS);
  EXPECT_LT(ReportStallAfterKill(watch, "learner", "updates", killed), kStallBoundS);
  ExpectCompleteCounts(outcome);
  EXPECT_EQ(Stat(outcome, "replay", "rows_inserted"), kSteps);
  // The killed actor's last batch may reach the replay after its successor started from an
  // older credit; the successor's copy is refused as a repeat, never stored.
  EXPECT_LE(Stat(outcome, "replay", "duplicate_batches"), 1);
}

TEST(Faults, KilledEvaluatorStallsNoUpdate) {
  TempDir dir("fault-evaluator-stall");
  const LaunchOptions options = FreeRunningProcessRun(dir, /*seed=*/16);
  StatsWatch watch(options.config.run_id());
  Clock::time_point killed;
  const RunOutcome outcome = RunAndSignal(options, "unthrottle-evaluator", SIGKILL, 1500, &killed);
  ASSERT_TRUE(outcome.completed);
  ExpectOneFault(outcome, "evaluator", "restarted after");
  EXPECT_LT(ReportStallAfterKill(watch, "learner", "updates", killed), kStallBoundS);
  ExpectFullCurve(outcome.run_dir);
  ExpectCompleteCounts(outcome);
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
  StatsWatch watch(options.config.run_id());
  Clock::time_point killed;
  const RunOutcome outcome = RunAndSignal(options, "unthrottle-learner", SIGKILL, 900, &killed);
  ASSERT_TRUE(outcome.completed);
  // The recovery: a new learner process, its checkpoint, the updates since it done again.
  ReportProgressAfterKill(watch, "learner", "updates", killed);
  ExpectOneFault(outcome, "learner", "restarted from learner-");
  ExpectFullCurve(outcome.run_dir);
  ExpectCompleteCounts(outcome);
}

TEST(Faults, KilledReplayIsRestartedFromItsSnapshotAndNoAcknowledgedTransitionIsLost) {
  TempDir dir("fault-replay");
  LaunchOptions options = ProcessRun(dir, /*seed=*/13);
  options.config.mutable_replay()->set_snapshot_every_s(0.5);
  StatsWatch watch(options.config.run_id());
  Clock::time_point killed;
  // A run that starts fast collects 900 steps before the replay's first snapshot is written.
  const auto snapshot_written = [&] {
    return !replay::CompleteSnapshots(replay::SnapshotsDir(options.run_dir)).empty();
  };
  const RunOutcome outcome = RunAndSignal(options, "unthrottle-replay", SIGKILL, 900, &killed,
                                          /*arguments=*/{}, snapshot_written);
  ASSERT_TRUE(outcome.completed);
  // The recovery: a new replay from its snapshot, the actors' resends, the learner's requests
  // asked again (LearnerCore::kRequestResend).
  EXPECT_LT(ReportStallAfterKill(watch, "learner", "updates", killed), kReplayRestartStallBoundS);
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
