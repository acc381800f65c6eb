// The evaluator role (deploy/evaluator_service.h) over DDS, the test playing the learner: a
// result waits for both readers of eval_results, gives up past reader_timeout naming what it
// waited for, and returns on STOP while it waits.

#include "deploy/evaluator_service.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <string>
#include <thread>

#include "common/role_context.h"
#include "common/run_participant.h"
#include "deploy/run_folder.h"
#include "learner/run_backend.h"
#include "learner/train_step.h"
#include "proto/wire/participant.h"
#include "proto/wire/pubsub.h"
#include "proto/wire/topics.h"
#include "tests/deploy/run_test_util.h"

namespace unthrottle::deploy {
namespace {

using std::chrono::milliseconds;
using std::chrono::seconds;
using testing::ReadFile;
using testing::SmallToyRun;
using testing::TempDir;
using Clock = std::chrono::steady_clock;

constexpr uint64_t kStep = 400;

config::RunConfig EvaluatorRun(const std::string& tag) {
  config::RunConfig config = SmallToyRun(/*seed=*/1, /*steps=*/1000, "embedded");
  static int runs = 0;
  config.set_run_id("evaluator-test-" + tag + "-" + std::to_string(::getpid()) + "-" +
                    std::to_string(runs++));
  return ResolveRunConfig(config);
}

// The evaluator's participant and the test's (the learner's side), and a snapshot of step
// kStep that the evaluator's reader has been sent.
class EvaluatorServiceTest : public ::testing::Test {
 protected:
  EvaluatorServiceTest()
      : dir_("evaluator-wait"),
        config_(EvaluatorRun("wait")),
        evaluator_side_(RunParticipant(config_, "evaluator")),
        learner_side_(RunParticipant(config_, "learner")),
        context_{config_, evaluator_side_, dir_.path(), stop_} {}

  // Sends the snapshot once the evaluator's reader matched (the topic is volatile).
  void SendSnapshot() {
    wire::Publisher<msg::EvalSnapshot> snapshots(learner_side_, wire::kEvalSnapshotsTopic);
    ASSERT_TRUE(wire::WaitForMatched(snapshots, 1, seconds(20)))
        << "the evaluator's snapshot reader never matched";
    learner::Trainer trainer(learner::MakeRunBackend(config_), config_.sac().batch_size());
    snapshots.Publish(trainer.Snapshot(kStep, /*final=*/false, /*update=*/100));
  }

  bool CurveHasTheResult() const {
    return ReadFile(dir_.path() / "curve.csv").find("\n" + std::to_string(kStep) + ",") !=
           std::string::npos;
  }

  TempDir dir_;
  const config::RunConfig config_;
  wire::Participant evaluator_side_;
  wire::Participant learner_side_;
  std::atomic<bool> stop_{false};
  const RoleContext context_;
};

// Ends the evaluator with the host's stop after `limit`, so that a snapshot that never comes
// fails the test instead of hanging it.
class Watchdog {
 public:
  Watchdog(std::atomic<bool>& stop, Clock::duration limit)
      : thread_([&stop, limit, this] {
          const Clock::time_point until = Clock::now() + limit;
          while (!done_ && Clock::now() < until) std::this_thread::sleep_for(milliseconds(10));
          if (!done_) stop = true;
        }) {}
  ~Watchdog() {
    done_ = true;
    thread_.join();
  }

 private:
  std::atomic<bool> done_{false};
  std::thread thread_;
};

TEST_F(EvaluatorServiceTest, GivesUpWhenBothResultReadersDoNotMatchNamingThemAndTheTopic) {
  EvaluatorServiceOptions options;
  options.reader_timeout = seconds(2);
  EvaluatorService evaluator(context_, options);
  // One of the two readers (the launcher's) is there: not enough.
  wire::Subscriber<msg::EvalResult> launcher(learner_side_, wire::kEvalResultsTopic);
  ASSERT_TRUE(wire::WaitForMatched(launcher, 1, seconds(20)));
  SendSnapshot();
  std::string error;
  const Clock::time_point started = Clock::now();
  {
    Watchdog watchdog(stop_, seconds(30));
    try {
      evaluator.Run();
    } catch (const std::runtime_error& thrown) {
      error = thrown.what();
    }
  }
  EXPECT_FALSE(stop_) << "the snapshot never came to the evaluator";
  EXPECT_NE(error.find("evaluator: gave up waiting for the launcher's and the learner's readers "
                       "on 'eval_results' after 2 s"),
            std::string::npos)
      << error;
  EXPECT_LT(Clock::now() - started, seconds(30));
  EXPECT_TRUE(CurveHasTheResult()) << "the result goes on the curve before its readers are awaited";
  EXPECT_FALSE(launcher.Take(milliseconds(200)).has_value()) << "published to one reader of two";
}

TEST_F(EvaluatorServiceTest, ReturnsOnStopWhileItWaitsForTheResultReaders) {
  EvaluatorService evaluator(context_);  // the default reader_timeout: a minute
  wire::Publisher<msg::Control> control(learner_side_, wire::kControlTopic);
  ASSERT_TRUE(wire::WaitForMatched(control, 1, seconds(20)));
  std::string error;
  std::thread role([&] {
    try {
      evaluator.Run();
    } catch (const std::exception& thrown) {
      error = thrown.what();
    }
  });
  SendSnapshot();
  // On the curve: it is past the evaluation, waiting for readers that never come.
  const Clock::time_point until = Clock::now() + seconds(30);
  while (!CurveHasTheResult() && Clock::now() < until)
    std::this_thread::sleep_for(milliseconds(10));
  const bool evaluated = CurveHasTheResult();
  msg::Control stop;
  stop.set_command(msg::Control::COMMAND_STOP);
  stop.set_reason("test: stop while the evaluator waits");
  const Clock::time_point sent = Clock::now();
  control.Publish(stop);
  {
    Watchdog watchdog(stop_, seconds(20));
    role.join();
  }
  EXPECT_TRUE(evaluated) << "the evaluator never evaluated the snapshot";
  EXPECT_FALSE(stop_) << "STOP did not end the wait; the host's stop did";
  EXPECT_LT(Clock::now() - sent, seconds(5));
  EXPECT_EQ(error, "");
}

TEST(EvaluatorService, RefusesAReaderTimeoutThatIsNotPositive) {
  TempDir dir("evaluator-timeout");
  const config::RunConfig config = EvaluatorRun("timeout");
  wire::Participant participant(RunParticipant(config, "evaluator"));
  std::atomic<bool> stop{false};
  const RoleContext context{config, participant, dir.path(), stop};
  EvaluatorServiceOptions options;
  options.reader_timeout = seconds(0);
  try {
    EvaluatorService evaluator(context, options);
    ADD_FAILURE() << "a reader_timeout of 0 was accepted";
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("evaluator: reader_timeout must be positive"),
              std::string::npos)
        << error.what();
  }
}

}  // namespace
}  // namespace unthrottle::deploy
