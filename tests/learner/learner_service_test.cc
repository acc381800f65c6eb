// The learner role over DDS, on a thread of this process, against the test playing the
// replay (answers each SampleRequest), the evaluator (reads snapshots) and the launcher
// (Control, stats): the run protocol as the learner must follow it.

#include "learner/learner_service.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <thread>
#include <tuple>

#include "common/run_config.h"
#include "common/seconds.h"
#include "learner/checkpoint_file.h"
#include "proto/wire/participant.h"
#include "proto/wire/pubsub.h"
#include "proto/wire/topics.h"
#include "tests/learner/learner_test_util.h"
#include "tests/learner/wire_test_util.h"

namespace unthrottle::learner {
namespace {

using testing::Options;
using testing::UniqueRunId;

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;
using std::chrono::seconds;

constexpr int kObs = 2;
constexpr int kAct = 1;
constexpr int kBatch = 16;

// T = 40, ls = 10, ups = 1: U = 30 updates; evaluation every 10 steps.
config::RunConfig MakeConfig(const std::string& tag) {
  config::RunConfig config;
  config.set_run_id(UniqueRunId("learner-" + tag));
  config.set_seed(3);
  config.set_total_steps(40);
  config.mutable_env()->set_obs_dim(kObs);
  config.mutable_env()->set_act_dim(kAct);
  config.mutable_sac()->add_hidden(16);
  config.mutable_sac()->set_batch_size(kBatch);
  config.mutable_replay()->set_learning_starts(10);
  config.mutable_eval()->set_eval_every(10);
  return config;
}

// The learner on its own thread; Join() rethrows what Run threw.
class RunningLearner {
 public:
  RunningLearner(const config::RunConfig& config, const fs::path& run_dir,
                 LearnerServiceOptions options = {})
      : config_(config),
        participant_(Options(config.run_id(), "learner")),
        context_{config_, participant_, run_dir, stop_},
        service_(context_, options),
        thread_([this] {
          try {
            service_.Run();
          } catch (...) {
            error_ = std::current_exception();
          }
          finished_ = true;
        }) {}
  ~RunningLearner() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
  }
  bool finished() const { return finished_; }
  void Join() {
    thread_.join();
    if (error_) std::rethrow_exception(error_);
  }

 private:
  config::RunConfig config_;
  wire::Participant participant_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> finished_{false};
  RoleContext context_;
  LearnerService service_;
  std::exception_ptr error_;
  std::thread thread_;
};

// The learner's counterparts. Answers request k with a batch whose env_steps = ls + k, as a
// lockstep replay would; `corrupt` names indices whose batch gets a NaN reward.
class Counterparts {
 public:
  explicit Counterparts(const config::RunConfig& config)
      : config_(config),
        participant_(Options(config.run_id(), "test")),
        requests_(participant_, wire::kSampleRequestsTopic),
        batches_(participant_, wire::kSampleBatchesTopic),
        snapshots_(participant_, wire::kEvalSnapshotsTopic),
        weights_(participant_, wire::kWeightsTopic),
        stats_(participant_, wire::kStatsTopic),
        stats_out_(participant_, wire::kStatsTopic),
        control_(participant_, wire::kControlTopic),
        control_in_(participant_, wire::kControlTopic) {}

  // Serves requests and collects everything until the final snapshot arrived, `until` holds,
  // or `timeout` passed.
  template <class Until>
  void Serve(const std::set<uint64_t>& corrupt, Until until, std::chrono::nanoseconds timeout) {
    const auto deadline = Clock::now() + timeout;
    Rng rng(4);
    while (Clock::now() < deadline && !final_ && !until()) {
      // `until` between requests too: a fast learner asks for the next one at once.
      for (auto request = requests_.Poll(); request && !until(); request = requests_.Poll()) {
        const uint64_t k = request->message.request_index();
        requested_.push_back(k);
        ASSERT_TRUE(wire::WaitForMatched(batches_, 1, seconds(10)));
        // The weights topic keeps only the newest version for a reader: take what is there
        // (version 0 went out before request 1) before the batch lets the learner replace it.
        TakeWeights();
        batches_.Publish(Batch(rng, k, corrupt.count(k) > 0));
      }
      while (auto snapshot = snapshots_.Poll()) {
        snapshots_seen_.push_back(snapshot->message);
        final_ = final_ || snapshot->message.final();
      }
      TakeWeights();
      while (auto stats = stats_.Poll())
        if (stats->message.role() == "learner") last_stats_ = stats->message;
      std::this_thread::sleep_for(milliseconds(1));
    }
  }
  // Drains stats and weights for a while (the learner's last ones come as it returns: the
  // final weights after the final snapshot).
  void CollectStats(std::chrono::nanoseconds duration) {
    const auto deadline = Clock::now() + duration;
    while (Clock::now() < deadline) {
      TakeWeights();
      if (auto stats = stats_.Take(milliseconds(10)))
        if (stats->message.role() == "learner") last_stats_ = stats->message;
    }
  }
  void Stop() {
    ASSERT_TRUE(wire::WaitForMatched(control_, 1, seconds(10)));
    msg::Control control;
    control.set_command(msg::Control::COMMAND_STOP);
    control.set_reason("test");
    control_.Publish(control);
  }
  // Stats as the replay publishes them (role "replay"), with nothing served.
  void PublishReplayStats() {
    msg::Stats stats;
    stats.set_role("replay");
    stats_out_.Publish(stats);
  }
  // The first Control STOP from the learner within `timeout`.
  std::optional<msg::Control> TakeLearnersStop(std::chrono::nanoseconds timeout) {
    const auto deadline = Clock::now() + timeout;
    while (Clock::now() < deadline)
      if (auto control = control_in_.Take(milliseconds(10)))
        if (control->sender == "learner" &&
            control->message.command() == msg::Control::COMMAND_STOP)
          return control->message;
    return std::nullopt;
  }
  double Stat(const std::string& name) const {
    const auto found = last_stats_.values().find(name);
    return found == last_stats_.values().end() ? std::nan("") : found->second;
  }

  const std::vector<uint64_t>& requested() const { return requested_; }
  const std::vector<msg::EvalSnapshot>& snapshots() const { return snapshots_seen_; }
  const std::vector<uint64_t>& weight_versions() const { return weight_versions_; }

 private:
  void TakeWeights() {
    while (auto weights = weights_.Poll()) weight_versions_.push_back(weights->message.version());
  }
  msg::SampleBatch Batch(Rng& rng, uint64_t k, bool corrupt) {
    msg::SampleBatch batch =
        testing::ToSampleBatch(testing::RandomBatch(rng, kBatch, kObs, kAct), kObs, kAct, k,
                               config_.replay().learning_starts() + k);
    if (corrupt) batch.set_reward(3, std::numeric_limits<float>::quiet_NaN());
    return batch;
  }

  config::RunConfig config_;
  wire::Participant participant_;
  wire::Subscriber<msg::SampleRequest> requests_;
  wire::Publisher<msg::SampleBatch> batches_;
  wire::Subscriber<msg::EvalSnapshot> snapshots_;
  wire::Subscriber<msg::PolicyWeights> weights_;
  wire::Subscriber<msg::Stats> stats_;
  wire::Publisher<msg::Stats> stats_out_;
  wire::Publisher<msg::Control> control_;
  wire::Subscriber<msg::Control> control_in_;
  std::vector<uint64_t> requested_;
  std::vector<msg::EvalSnapshot> snapshots_seen_;
  std::vector<uint64_t> weight_versions_;
  msg::Stats last_stats_;
  bool final_ = false;
};

class LearnerServiceTest : public ::testing::Test {
 protected:
  void SetUp() override {
    run_dir_ = fs::temp_directory_path() /
               ("learner_service_test_" + std::to_string(::getpid()) + "_" +
                ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(run_dir_);
    fs::create_directories(run_dir_);
  }
  void TearDown() override { fs::remove_all(run_dir_); }
  fs::path run_dir_;
};

TEST_F(LearnerServiceTest, FollowsTheRunProtocolToTheFinalSnapshot) {
  config::RunConfig config = MakeConfig("protocol");
  config.mutable_sac()->set_checkpoint_every(12);
  ValidateRunConfig(config);
  Counterparts counterparts(config);
  RunningLearner learner(config, run_dir_);
  counterparts.Serve(
      {}, [] { return false; }, seconds(60));
  learner.Join();
  counterparts.CollectStats(milliseconds(300));

  std::vector<uint64_t> expected_requests;
  for (uint64_t k = 1; k <= 30; ++k) expected_requests.push_back(k);
  EXPECT_EQ(counterparts.requested(), expected_requests);
  ASSERT_FALSE(counterparts.weight_versions().empty());
  EXPECT_EQ(counterparts.weight_versions().front(), 0u);
  EXPECT_EQ(counterparts.weight_versions().back(), 30u);
  // 10 = learning_starts is of the initial weights (every step up to it is collected before
  // update 1); env_steps of batch k is 10 + k, so 20 is passed at update 10, 30 at 20; 40 = T
  // is the final one.
  const std::vector<std::tuple<uint64_t, uint64_t, bool>> expected_snapshots = {
      {10, 0, false}, {20, 10, false}, {30, 20, false}, {40, 30, true}};
  ASSERT_EQ(counterparts.snapshots().size(), expected_snapshots.size());
  for (size_t i = 0; i < expected_snapshots.size(); ++i) {
    const msg::EvalSnapshot& snapshot = counterparts.snapshots()[i];
    EXPECT_EQ(snapshot.env_step(), std::get<0>(expected_snapshots[i])) << i;
    EXPECT_EQ(snapshot.update(), std::get<1>(expected_snapshots[i])) << i;
    EXPECT_EQ(snapshot.final(), std::get<2>(expected_snapshots[i])) << i;
    EXPECT_EQ(snapshot.weights().version(), snapshot.update()) << i;
    EXPECT_EQ(snapshot.weights().tensors_size(), 6) << i;
  }
  for (const char* name : {"learner-12.ckpt", "learner-24.ckpt", "learner-30.ckpt"})
    EXPECT_TRUE(fs::exists(run_dir_ / "checkpoints" / name)) << name;
  const ckpt::Checkpoint last = ReadCheckpointFile(run_dir_ / "checkpoints" / "learner-30.ckpt");
  EXPECT_EQ(last.updates(), 30u);
  EXPECT_EQ(last.env_steps(), 40u);
  EXPECT_EQ(last.config().run_id(), config.run_id());
  EXPECT_EQ(counterparts.Stat("updates"), 30);
  EXPECT_EQ(counterparts.Stat("rejected_batches"), 0);
}

TEST_F(LearnerServiceTest, RejectsANonFiniteBatchCountsItAndCarriesOn) {
  config::RunConfig config = MakeConfig("reject");
  Counterparts counterparts(config);
  RunningLearner learner(config, run_dir_);
  counterparts.Serve(
      {5}, [] { return false; }, seconds(60));
  learner.Join();
  counterparts.CollectStats(milliseconds(300));
  EXPECT_EQ(counterparts.requested().size(), 30u);
  ASSERT_FALSE(counterparts.snapshots().empty());
  EXPECT_TRUE(counterparts.snapshots().back().final());
  EXPECT_EQ(counterparts.Stat("rejected_batches"), 1);
  EXPECT_EQ(counterparts.Stat("applied_updates"), 29);
  const ckpt::Checkpoint last = ReadCheckpointFile(run_dir_ / "checkpoints" / "learner-30.ckpt");
  EXPECT_EQ(last.updates(), 29u);  // gradient steps: the rejected batch applied none
}

TEST_F(LearnerServiceTest, StopsOnControlStopAndWritesACheckpoint) {
  config::RunConfig config = MakeConfig("stop");
  Counterparts counterparts(config);
  RunningLearner learner(config, run_dir_);
  // Serve only the first few requests, then stop the learner while it waits for batch 6.
  counterparts.Serve(
      {}, [&] { return counterparts.requested().size() >= 5; }, seconds(30));
  std::this_thread::sleep_for(milliseconds(200));
  counterparts.Stop();
  const auto deadline = Clock::now() + seconds(10);
  while (!learner.finished() && Clock::now() < deadline)
    std::this_thread::sleep_for(milliseconds(5));
  ASSERT_TRUE(learner.finished());
  learner.Join();
  bool found = false;
  for (const auto& entry : fs::directory_iterator(run_dir_ / "checkpoints")) {
    found = true;
    EXPECT_GE(ReadCheckpointFile(entry.path()).updates(), 1u);
  }
  EXPECT_TRUE(found);
  for (const auto& snapshot : counterparts.snapshots()) EXPECT_FALSE(snapshot.final());
}

TEST_F(LearnerServiceTest, AReplayHeardByItsStatsWaitsItsSilenceForTheLostTimeStopsTheRun) {
  config::RunConfig config = MakeConfig("replay-lost");
  Counterparts counterparts(config);
  LearnerServiceOptions options;
  options.replay_lost_after = seconds(1);
  RunningLearner learner(config, run_dir_, options);
  counterparts.Serve(
      {}, [&] { return counterparts.requested().size() >= 5; }, seconds(30));
  // The replay serves nothing more but is alive: its stats come every 200 ms for 2 s.
  for (int i = 0; i < 10; ++i) {
    counterparts.PublishReplayStats();
    std::this_thread::sleep_for(milliseconds(200));
  }
  EXPECT_FALSE(learner.finished()) << "taken for lost while its stats came";
  // Then silence, while the test's participant (its reader on sample_requests) stays.
  const auto silent_since = Clock::now();
  const std::optional<msg::Control> stop = counterparts.TakeLearnersStop(seconds(10));
  ASSERT_TRUE(stop) << "no Control STOP from the learner";
  EXPECT_GE(Seconds(Clock::now() - silent_since), 0.8);
  // "silent for 1 s", or a little more on a loaded machine.
  const std::string& reason = stop->reason();
  EXPECT_EQ(reason.rfind("learner: the replay was silent for ", 0), 0u) << reason;
  EXPECT_NE(reason.find(" s (no sample batch, no stats) with 5 of 30 updates done: taken for "
                        "lost (its process or the network to its host is gone); the run stops"),
            std::string::npos)
      << reason;
  try {
    learner.Join();
    ADD_FAILURE() << "Run returned";
  } catch (const std::runtime_error& error) {
    EXPECT_EQ(error.what(), stop->reason());
  }
  EXPECT_TRUE(fs::exists(run_dir_ / "checkpoints" / "learner-5.ckpt")) << "the work done is kept";
}

TEST_F(LearnerServiceTest, PublishesTheFinalSnapshotAtOnceWhenThereIsNothingToLearn) {
  config::RunConfig config = MakeConfig("nothing");
  config.set_total_steps(10);  // = learning_starts: U = 0
  config.mutable_eval()->set_eval_at_start(true);
  Counterparts counterparts(config);
  RunningLearner learner(config, run_dir_);
  counterparts.Serve(
      {}, [] { return false; }, seconds(30));
  learner.Join();
  EXPECT_TRUE(counterparts.requested().empty());
  ASSERT_EQ(counterparts.snapshots().size(), 2u);
  EXPECT_EQ(counterparts.snapshots()[0].env_step(), 0u);
  EXPECT_FALSE(counterparts.snapshots()[0].final());
  EXPECT_EQ(counterparts.snapshots()[1].env_step(), 10u);
  EXPECT_TRUE(counterparts.snapshots()[1].final());
}

TEST(LearnerService, RefusesAConfigWithoutSpaces) {
  config::RunConfig config = MakeConfig("spaces");
  config.mutable_env()->clear_obs_dim();
  wire::Participant participant(Options(config.run_id(), "learner"));
  std::atomic<bool> stop{false};
  const RoleContext context{config, participant, fs::temp_directory_path(), stop};
  EXPECT_THROW(LearnerService service(context), std::invalid_argument);
}

TEST(LearnerService, RefusesAMissingWarmStartFile) {
  config::RunConfig config = MakeConfig("warm");
  config.mutable_sac()->set_warm_start("/nonexistent/learner.ckpt");
  wire::Participant participant(Options(config.run_id(), "learner"));
  std::atomic<bool> stop{false};
  const RoleContext context{config, participant, fs::temp_directory_path(), stop};
  EXPECT_THROW(LearnerService service(context), CheckpointError);
}

}  // namespace
}  // namespace unthrottle::learner
