// The replay service over DDS, as threads of this process, against a fake actor, learner and
// launcher that follow the run protocol.

#include "replay/replay_service.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>

#include "replay/snapshot.h"
#include "tests/replay/fake_roles.h"
#include "tests/replay/test_data.h"

namespace unthrottle::replay {
namespace {

namespace fs = std::filesystem;
using test_data::FakeActor;
using test_data::FakeLauncher;
using test_data::FakeLearner;
using test_data::MakeBatch;
using test_data::MakeConfig;
using test_data::milliseconds;
using test_data::seconds;

// A ReplayService running on its own thread until destroyed (or a Control STOP).
class RunningReplay {
 public:
  RunningReplay(const config::RunConfig& config, const fs::path& run_dir,
                ReplayServiceOptions options = {})
      : config_(config),
        participant_(test_data::Options(config.run_id(), "replay")),
        context_{config_, participant_, run_dir, stop_},
        service_(context_, options),
        thread_([this] {
          try {
            service_.Run();
          } catch (const std::runtime_error& error) {
            error_ = error.what();
          }
        }) {}
  ~RunningReplay() { Stop(); }

  // Sets ctx.stop and waits for Run to return.
  void Stop() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
  }
  // Waits for Run to return by itself (after a Control STOP).
  void Join() { thread_.join(); }
  // What Run threw (after Join).
  const std::string& error() const { return error_; }

 private:
  config::RunConfig config_;
  wire::Participant participant_;
  std::atomic<bool> stop_{false};
  RoleContext context_;
  ReplayService service_;
  std::string error_;
  std::thread thread_;
};

class ReplayServiceTest : public ::testing::Test {
 protected:
  void SetUp() override {
    run_dir_ = fs::temp_directory_path() /
               ("replay_service_test_" + std::to_string(::getpid()) + "_" +
                ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(run_dir_);
    fs::create_directories(run_dir_);
  }
  void TearDown() override { fs::remove_all(run_dir_); }

  fs::path run_dir_;
};

double Value(const msg::Stats& stats, const char* name) {
  const auto found = stats.values().find(name);
  return found == stats.values().end() ? std::nan("") : found->second;
}

TEST_F(ReplayServiceTest, CorruptBatchIsRejectedAndCountedAndTheLockstepRunGoesOn) {
  config::RunConfig config = MakeConfig(/*capacity=*/100, /*learning_starts=*/2,
                                        /*updates_per_step=*/1.0, /*max_step_lead=*/1,
                                        /*total_steps=*/12);
  config.set_run_id(test_data::UniqueRunId("corrupt"));
  const uint64_t updates = 10;
  RunningReplay replay(config, run_dir_);
  FakeActor actor(config.run_id(), /*actor_id=*/0);
  FakeLearner learner(config.run_id());
  FakeLauncher launcher(config.run_id());
  ASSERT_TRUE(actor.WaitForReplay(seconds(10)));
  ASSERT_TRUE(learner.WaitForReplay(seconds(10)));
  ASSERT_TRUE(launcher.WaitForReplay(seconds(10)));

  uint64_t steps = 0;
  uint64_t requested = 0;
  uint64_t served = 0;
  bool corrupted = false;
  const auto deadline = test_data::Clock::now() + seconds(30);
  while (served < updates) {
    ASSERT_LT(test_data::Clock::now(), deadline)
        << "stalled at step " << steps << " with " << served << " batches";
    while (requested < updates && requested < served + 2) learner.Request(++requested, 8);
    const auto credit = actor.AwaitCredit(
        [&](const msg::Credit& c) { return c.max_actor_steps() > steps; }, milliseconds(20));
    if (credit) {
      if (steps + 1 == 4 && !corrupted) {
        msg::TransitionBatch bad = MakeBatch(/*actor=*/0, /*first_step=*/4, /*count=*/1);
        bad.set_obs(1, std::numeric_limits<float>::quiet_NaN());
        actor.Send(bad);
        corrupted = true;
      }
      ++steps;
      actor.Send(MakeBatch(/*actor=*/0, steps, /*count=*/1));
    }
    if (auto batch = learner.Take(milliseconds(1))) {
      ++served;
      EXPECT_EQ(batch->request_index(), served);
      // Lockstep: request k is served with exactly learning_starts + k transitions.
      EXPECT_EQ(batch->env_steps(), 2 + served);
      for (float reward : batch->reward()) EXPECT_LE(reward, static_cast<float>(2 + served));
    }
  }
  EXPECT_EQ(steps, 12u);
  const auto final_credit =
      actor.AwaitCredit([](const msg::Credit& c) { return c.inserted_total() == 12; }, seconds(2));
  ASSERT_TRUE(final_credit);
  EXPECT_EQ(final_credit->max_actor_steps(), 12u);
  EXPECT_TRUE(final_credit->budget_exhausted());

  const auto stats =
      launcher.AwaitStats([](const msg::Stats& s) { return Value(s, "served") == 10; }, seconds(3));
  ASSERT_TRUE(stats);
  EXPECT_EQ(Value(*stats, "rejected_batches"), 1);
  EXPECT_EQ(Value(*stats, "accepted_batches"), 12);
  EXPECT_EQ(Value(*stats, "inserted_total"), 12);
  EXPECT_EQ(Value(*stats, "size"), 12);
  EXPECT_EQ(Value(*stats, "transitions_gaps"), 0);
  EXPECT_DOUBLE_EQ(Value(*stats, "measured_ratio"), 1.0);

  launcher.Send(msg::Control::COMMAND_STOP);
  replay.Join();
  // A finished run takes no snapshot.
  EXPECT_TRUE(CompleteSnapshots(SnapshotsDir(run_dir_)).empty());
}

TEST_F(ReplayServiceTest, RestartedActorGetsItsCreditAgainAndItsRepeatedStepsAreRejected) {
  config::RunConfig config = MakeConfig(/*capacity=*/100, /*learning_starts=*/50,
                                        /*updates_per_step=*/1.0, /*max_step_lead=*/1,
                                        /*total_steps=*/100);
  config.set_run_id(test_data::UniqueRunId("restart"));
  RunningReplay replay(config, run_dir_);
  FakeLauncher launcher(config.run_id());
  {
    FakeActor actor(config.run_id(), /*actor_id=*/0);
    ASSERT_TRUE(actor.WaitForReplay(seconds(10)));
    actor.Send(MakeBatch(/*actor=*/0, /*first_step=*/1, /*count=*/3));
    ASSERT_TRUE(actor.AwaitCredit([](const msg::Credit& c) { return c.actor_inserted() == 3; },
                                  seconds(5)));
  }
  // The restarted actor (a new participant and writer, numbering from 1 again) hears where it
  // stands from the periodic re-publication: nothing changes in the table meanwhile.
  FakeActor restarted(config.run_id(), /*actor_id=*/0);
  ASSERT_TRUE(restarted.WaitForReplay(seconds(10)));
  const auto credit = restarted.AwaitCredit(
      [](const msg::Credit& c) { return c.actor_inserted() == 3; }, seconds(2));
  ASSERT_TRUE(credit);
  EXPECT_EQ(credit->max_actor_steps(), 51u);
  restarted.Send(MakeBatch(/*actor=*/0, /*first_step=*/2, /*count=*/2));  // already stored
  restarted.Send(MakeBatch(/*actor=*/0, /*first_step=*/4, /*count=*/2));
  ASSERT_TRUE(restarted.AwaitCredit([](const msg::Credit& c) { return c.actor_inserted() == 5; },
                                    seconds(5)));
  const auto stats = launcher.AwaitStats(
      [](const msg::Stats& s) { return Value(s, "inserted_total") == 5; }, seconds(3));
  ASSERT_TRUE(stats);
  EXPECT_EQ(Value(*stats, "duplicate_batches"), 1);
  EXPECT_EQ(Value(*stats, "size"), 5);
  EXPECT_EQ(Value(*stats, "transitions_gaps"), 0);
}

TEST_F(ReplayServiceTest, SnapshotsOnRequestAndWhenTheHostStopsIt) {
  config::RunConfig config = MakeConfig(/*capacity=*/100, /*learning_starts=*/50,
                                        /*updates_per_step=*/1.0, /*max_step_lead=*/1,
                                        /*total_steps=*/100);
  config.set_run_id(test_data::UniqueRunId("snapshot"));
  ReplayServiceOptions options;
  options.snapshot_on_stop = true;
  RunningReplay replay(config, run_dir_, options);
  FakeActor actor(config.run_id(), /*actor_id=*/0);
  FakeLauncher launcher(config.run_id());
  ASSERT_TRUE(actor.WaitForReplay(seconds(10)));
  ASSERT_TRUE(launcher.WaitForReplay(seconds(10)));
  actor.Send(MakeBatch(/*actor=*/0, /*first_step=*/1, /*count=*/4));
  ASSERT_TRUE(
      actor.AwaitCredit([](const msg::Credit& c) { return c.actor_inserted() == 4; }, seconds(5)));
  launcher.Send(msg::Control::COMMAND_SNAPSHOT);
  ASSERT_TRUE(launcher.AwaitStats([](const msg::Stats& s) { return Value(s, "snapshots") == 1; },
                                  seconds(5)));
  actor.Send(MakeBatch(/*actor=*/0, /*first_step=*/5, /*count=*/2));
  ASSERT_TRUE(
      actor.AwaitCredit([](const msg::Credit& c) { return c.actor_inserted() == 6; }, seconds(5)));
  replay.Stop();

  const std::vector<fs::path> snapshots = CompleteSnapshots(SnapshotsDir(run_dir_));
  ASSERT_EQ(snapshots.size(), 2u);
  EXPECT_EQ(LoadSnapshot(snapshots[1], config).limiter().inserted_total(), 4u);
  EXPECT_EQ(LoadSnapshot(snapshots[0], config).limiter().inserted_total(), 6u);
}

// A replay that takes the learner for lost after `after`.
ReplayServiceOptions LearnerLostAfter(std::chrono::milliseconds after) {
  ReplayServiceOptions options;
  options.learner_lost_after = after;
  return options;
}

TEST_F(ReplayServiceTest, ALearnerSilentForTheLostTimeStopsTheRunWithAMessageNamingIt) {
  config::RunConfig config = MakeConfig(/*capacity=*/100, /*learning_starts=*/2);
  config.set_total_steps(12);
  config.set_run_id(test_data::UniqueRunId("learner-lost"));
  RunningReplay replay(config, run_dir_, LearnerLostAfter(seconds(1)));
  FakeLearner learner(config.run_id());
  wire::Participant actor(test_data::Options(config.run_id(), "actor/0"));
  wire::Subscriber<msg::Control> control(actor, wire::kControlTopic);
  ASSERT_TRUE(learner.WaitForReplay(seconds(10)));
  ASSERT_TRUE(wire::WaitForMatched(control, 1, seconds(10)));
  learner.Request(1, /*batch_size=*/4);  // heard from once, then never again
  const auto requested = test_data::Clock::now();
  std::optional<wire::Received<msg::Control>> stop;
  while (!stop && test_data::Clock::now() - requested < seconds(10)) {
    stop = control.Take(milliseconds(50));
    if (stop && stop->message.command() != msg::Control::COMMAND_STOP) stop.reset();
  }
  ASSERT_TRUE(stop) << "no STOP from the replay";
  const double after_s = std::chrono::duration<double>(test_data::Clock::now() - requested).count();
  EXPECT_GE(after_s, 1.0);
  EXPECT_LT(after_s, 5.0);
  EXPECT_EQ(stop->sender, "replay");
  EXPECT_NE(stop->message.reason().find("the learner was silent for 1 s"), std::string::npos)
      << stop->message.reason();
  EXPECT_NE(stop->message.reason().find("0 of 10 updates served"), std::string::npos)
      << stop->message.reason();
  replay.Join();
  EXPECT_NE(replay.error().find("taken for lost"), std::string::npos) << replay.error();
}

TEST_F(ReplayServiceTest, ALearnerDoneWithEveryUpdateIsNotTakenForLost) {
  config::RunConfig config = MakeConfig(/*capacity=*/100, /*learning_starts=*/0);
  config.set_total_steps(2);
  config.mutable_replay()->set_max_step_lead(4);
  config.set_run_id(test_data::UniqueRunId("learner-done"));
  RunningReplay replay(config, run_dir_, LearnerLostAfter(milliseconds(500)));
  FakeActor actor(config.run_id(), /*actor_id=*/0);
  FakeLearner learner(config.run_id());
  ASSERT_TRUE(actor.WaitForReplay(seconds(10)));
  ASSERT_TRUE(learner.WaitForReplay(seconds(10)));
  actor.Send(MakeBatch(/*actor=*/0, /*first_step=*/1, /*count=*/2));
  learner.Request(1, 1);
  learner.Request(2, 1);
  ASSERT_TRUE(learner.Take(seconds(5)));
  ASSERT_TRUE(learner.Take(seconds(5)));
  // The learner is done with the replay; its silence now is no loss.
  std::this_thread::sleep_for(seconds(2));
  replay.Stop();
  EXPECT_EQ(replay.error(), "") << "Run threw";
}

}  // namespace
}  // namespace unthrottle::replay
