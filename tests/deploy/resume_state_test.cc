// The pieces a resume and a restart are made of, one by one: an environment's saved episode,
// the collector's state and the actor's state file, the resend log, the replay's handling of
// repeated requests, holes and requests from a learner ahead of it, and the curve file.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "actors/actor_state_file.h"
#include "actors/collector.h"
#include "actors/envs/toy/double_integrator.h"
#include "actors/resend_log.h"
#include "deploy/curve_file.h"
#include "replay/replay_core.h"
#include "tests/actors/policy_test_util.h"
#include "tests/deploy/run_test_util.h"
#include "tests/replay/test_data.h"

namespace unthrottle {
namespace {

namespace fs = std::filesystem;

TEST(EnvState, DoubleIntegratorContinuesASavedEpisodeExactly) {
  const config::EnvConfig config;
  actors::DoubleIntegrator original(config), restored(config);
  float obs[2], next_a[2], next_b[2];
  original.Reset(/*seed=*/3, obs);
  const float push = 0.7f;
  for (int i = 0; i < 10; ++i) original.Step(&push, obs);
  const std::optional<std::string> state = original.SaveState();
  ASSERT_TRUE(state.has_value());
  restored.RestoreState(*state);
  for (int i = 0; i < 30; ++i) {
    const float action = i % 3 == 0 ? -1.0f : 0.4f;
    const actors::StepResult a = original.Step(&action, next_a);
    const actors::StepResult b = restored.Step(&action, next_b);
    ASSERT_EQ(a.reward, b.reward) << "step " << i;
    ASSERT_EQ(a.terminated, b.terminated);
    ASSERT_EQ(a.truncated, b.truncated);
    ASSERT_EQ(next_a[0], next_b[0]);
    ASSERT_EQ(next_a[1], next_b[1]);
    if (a.terminated || a.truncated) break;
  }
}

TEST(EnvState, DoubleIntegratorRefusesAStateItDidNotWrite) {
  actors::DoubleIntegrator env{config::EnvConfig()};
  EXPECT_THROW(env.RestoreState("not a state"), std::invalid_argument);
}

config::RunConfig ToyActorConfig() {
  config::RunConfig config;
  config.set_run_id("resume-state-test");
  config.set_seed(5);
  config.mutable_actor()->set_envs_per_actor(3);
  return config;
}

// `steps` steps of all environments with a stochastic policy; the first `uniform` steps act
// uniformly. Returns the transitions, serialised batch by batch.
std::vector<std::string> Collect(actors::Collector& collector, actors::EigenPolicy& policy,
                                 int steps, int uniform) {
  std::vector<std::string> batches;
  std::vector<msg::EpisodeSummary> ended;
  for (int i = 0; i < steps; ++i) {
    msg::TransitionBatch batch;
    collector.Step(policy, /*count=*/i % 4 == 3 ? 2 : 3, i < uniform ? 1 : 0, batch, ended);
    batches.push_back(batch.SerializeAsString());
  }
  return batches;
}

TEST(CollectorState, ACollectorRestoredFromTheStateFileGoesOnBitIdentically) {
  const config::RunConfig config = ToyActorConfig();
  actors::EigenPolicy policy(actors::HeadBiasWeights(2, 1, /*mu_bias=*/0.3f, /*log_std=*/-0.5f));
  actors::Collector original(config, /*actor_id=*/1);
  Collect(original, policy, /*steps=*/150, /*uniform=*/40);  // past episode ends

  actors::state::ActorState saved;
  saved.set_format_version(actors::kActorStateFormat);
  actors::CollectorStateToProto(original.SaveState(), &saved);
  deploy::testing::TempDir dir("collector-state");
  const fs::path path = actors::ActorStatePath(dir.path(), 1);
  actors::WriteActorState(saved, path);
  const std::optional<actors::state::ActorState> read = actors::ReadActorState(path);
  ASSERT_TRUE(read.has_value());

  actors::Collector restored(config, /*actor_id=*/1);
  msg::TransitionBatch released;
  EXPECT_EQ(restored.RestoreState(actors::CollectorStateFromProto(*read), released), 0);
  EXPECT_EQ(released.count(), 0u);
  EXPECT_EQ(restored.steps(), original.steps());
  EXPECT_EQ(Collect(restored, policy, 200, 0), Collect(original, policy, 200, 0));
}

TEST(CollectorState, RefusesAStateOfAnotherShapeAndAHalfFile) {
  const config::RunConfig config = ToyActorConfig();
  actors::Collector collector(config, 0);
  actors::Collector::State state = collector.SaveState();
  state.envs.pop_back();
  msg::TransitionBatch released;
  EXPECT_THROW(collector.RestoreState(state, released), std::invalid_argument);

  deploy::testing::TempDir dir("collector-state-bad");
  const fs::path path = actors::ActorStatePath(dir.path(), 0);
  EXPECT_FALSE(actors::ReadActorState(path).has_value()) << "no file: no state";
  fs::create_directories(path.parent_path());
  std::ofstream(path) << "\x08\x01garbage";
  EXPECT_THROW(actors::ReadActorState(path), std::runtime_error);
}

msg::TransitionBatch Batch(uint32_t count) {
  return replay::test_data::MakeBatch(/*actor=*/0, /*first_step=*/1, count);
}

TEST(ResendLog, GivesWhatAReplayHoldingFewerTransitionsLacksAtBatchBoundaries) {
  actors::ResendLog log(/*max_bytes=*/1 << 20);
  log.Add(Batch(2), 2);
  log.Add(Batch(3), 5);
  log.Add(Batch(1), 6);
  ASSERT_TRUE(log.After(2).has_value());
  EXPECT_EQ(log.After(2)->size(), 2u);
  EXPECT_EQ(log.After(0)->size(), 3u);
  EXPECT_TRUE(log.After(6)->empty()) << "it holds all";
  EXPECT_FALSE(log.After(3).has_value()) << "not a batch boundary";
  EXPECT_FALSE(log.After(7).has_value()) << "more than was sent";

  log.Acknowledge(/*inserted=*/5, /*persisted=*/2);
  EXPECT_FALSE(log.After(0).has_value()) << "the snapshot covers the first batch: dropped";
  EXPECT_EQ(log.After(2)->size(), 2u) << "acknowledged but not persisted: kept";
  ASSERT_EQ(log.Unacknowledged().size(), 1u);
  EXPECT_EQ(log.Unacknowledged()[0].first, 6u);
}

TEST(ResendLog, KeepsAcknowledgedBatchesOnlyWithinItsMemoryBound) {
  actors::ResendLog log(/*max_bytes=*/1);
  log.Add(Batch(1), 1);
  log.Add(Batch(1), 2);
  log.Acknowledge(/*inserted=*/1, /*persisted=*/0);
  EXPECT_FALSE(log.After(0).has_value());
  EXPECT_EQ(log.After(1)->size(), 1u) << "not acknowledged: never dropped";
}

// A batch of `count` steps that says it follows the actor's first `sent_before`.
msg::TransitionBatch Continuing(uint64_t sent_before, uint32_t count) {
  msg::TransitionBatch batch =
      replay::test_data::MakeBatch(0, /*first_step=*/sent_before + 1, count);
  batch.set_sent_before(sent_before);
  return batch;
}

TEST(ReplayFaults, RefusesBatchesThatRepeatOrSkipTheActorsStream) {
  replay::ReplayCore core(replay::test_data::MakeConfig(/*capacity=*/100));
  EXPECT_EQ(core.Admit(Continuing(0, 2)).admission, replay::Admission::kInserted);
  EXPECT_EQ(core.Admit(Continuing(3, 1)).admission, replay::Admission::kRejected);
  EXPECT_EQ(core.counters().gap_batches, 1u);
  EXPECT_EQ(core.Admit(Continuing(1, 2)).admission, replay::Admission::kDuplicate);
  EXPECT_EQ(core.Admit(Continuing(2, 1)).admission, replay::Admission::kInserted);
  EXPECT_EQ(core.limiter().actor_inserted(0), 3u);
}

msg::SampleRequest Request(uint64_t k, bool repeat = false) {
  msg::SampleRequest request;
  request.set_request_index(k);
  request.set_batch_size(4);
  request.set_repeat(repeat);
  return request;
}

TEST(ReplayFaults, ARepeatedRequestIsServedAgainWithoutTouchingTheRunsOwnStream) {
  const config::RunConfig config = replay::test_data::MakeConfig(/*capacity=*/100);
  replay::ReplayCore core(config), untouched(config);
  for (replay::ReplayCore* c : {&core, &untouched}) {
    ASSERT_EQ(c->Admit(Continuing(0, 5)).admission, replay::Admission::kInserted);
    ASSERT_FALSE(c->AddRequest(Request(1)).has_value());
  }
  msg::SampleBatch batch, expected;
  ASSERT_TRUE(core.ServeNext(&batch));
  ASSERT_TRUE(untouched.ServeNext(&expected));
  ASSERT_FALSE(core.AddRequest(Request(1, /*repeat=*/true)).has_value());
  ASSERT_TRUE(core.ServeNext(&batch));
  EXPECT_EQ(batch.request_index(), 1u);
  EXPECT_EQ(core.counters().repeated_requests, 1u);
  EXPECT_EQ(core.limiter().served(), 1u) << "a repeat is not progress";
  // The next batch of the run is what it would have been without the repeat.
  for (replay::ReplayCore* c : {&core, &untouched}) {
    ASSERT_EQ(c->Admit(Continuing(5, 1)).admission, replay::Admission::kInserted);
    ASSERT_FALSE(c->AddRequest(Request(2)).has_value());
  }
  ASSERT_TRUE(core.ServeNext(&batch));
  ASSERT_TRUE(untouched.ServeNext(&expected));
  EXPECT_EQ(batch.SerializeAsString(), expected.SerializeAsString());
}

TEST(ReplayFaults, ARequestFromALearnerAheadCountsTheIndicesBetweenAsServed) {
  replay::ReplayCore core(replay::test_data::MakeConfig(/*capacity=*/100));
  ASSERT_EQ(core.Admit(Continuing(0, 10)).admission, replay::Admission::kInserted);
  ASSERT_FALSE(core.AddRequest(Request(6)).has_value());
  msg::SampleBatch batch;
  ASSERT_TRUE(core.ServeNext(&batch));
  EXPECT_EQ(batch.request_index(), 6u);
  EXPECT_EQ(core.counters().skipped_requests, 5u);
  EXPECT_EQ(core.limiter().served(), 6u);
}

TEST(CurveFile, ReadsBackWhatWasWrittenAndCutsOffAPartialLastLine) {
  deploy::testing::TempDir dir("curve");
  const fs::path path = dir.path() / "curve.csv";
  const std::vector<std::string> columns = {"reach_rate", "return"};
  msg::EvalResult first, last;
  first.set_env_step(400);
  first.set_update(100);
  (*first.mutable_metrics())["return"] = -123.25;
  (*first.mutable_metrics())["reach_rate"] = 0.5;
  last = first;
  last.set_env_step(800);
  last.set_final(true);
  {
    std::ofstream out(path);
    out << CurveHeader(columns) << CurveRow(first, columns) << CurveRow(last, columns) << "1200,9";
  }
  const Curve curve = deploy::ReadCurve(path);
  EXPECT_EQ(curve.columns, columns);
  ASSERT_EQ(curve.rows.size(), 2u);
  EXPECT_EQ(curve.rows[0].env_step(), 400u);
  EXPECT_EQ(curve.rows[0].metrics().at("return"), -123.25);
  EXPECT_TRUE(curve.rows[1].final());
  EXPECT_EQ(deploy::testing::ReadFile(path),
            CurveHeader(columns) + CurveRow(first, columns) + CurveRow(last, columns));
  std::ofstream(path, std::ios::app) << "400,x,0,1,2\n";
  EXPECT_THROW(deploy::ReadCurve(path), std::runtime_error);
}

}  // namespace
}  // namespace unthrottle
