#include "actors/collector.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <stdexcept>
#include <vector>

#include "actors/actor_state_file.h"
#include "actors/envs/toy/double_integrator.h"
#include "common/seeding.h"
#include "tests/actors/policy_test_util.h"
#include "tests/actors/scripted_env.h"

namespace unthrottle::actors {
namespace {

config::RunConfig ToyConfig(int envs_per_actor, uint64_t seed = 7) {
  config::RunConfig config;
  config.set_seed(seed);
  config.mutable_env()->set_name("double_integrator");
  config.mutable_actor()->set_envs_per_actor(envs_per_actor);
  return config;
}

// Steps `collector` `steps` times with all its environments, collecting everything sent.
msg::TransitionBatch StepAll(Collector& collector, EigenPolicy& policy, int steps, int uniform,
                             std::vector<msg::EpisodeSummary>* summaries = nullptr) {
  msg::TransitionBatch out;
  std::vector<msg::EpisodeSummary> ended;
  for (int i = 0; i < steps; ++i) {
    collector.Step(policy, collector.num_envs(), uniform, out, ended);
    if (summaries) summaries->insert(summaries->end(), ended.begin(), ended.end());
  }
  return out;
}

TEST(CollectorTest, SameSeedGivesBitIdenticalTransitions) {
  EigenPolicy policy(HeadBiasWeights(2, 1, /*mu_bias=*/0.3f, /*log_std_bias=*/0.0f));
  Collector a(ToyConfig(3), /*actor_id=*/1), b(ToyConfig(3), /*actor_id=*/1);
  const msg::TransitionBatch from_a = StepAll(a, policy, 300, /*uniform=*/1);
  const msg::TransitionBatch from_b = StepAll(b, policy, 300, /*uniform=*/1);
  EXPECT_EQ(from_a.count(), 900u);
  EXPECT_EQ(from_a.SerializeAsString(), from_b.SerializeAsString());
}

TEST(CollectorTest, OtherActorOrSeedGivesOtherTransitions) {
  EigenPolicy policy(HeadBiasWeights(2, 1, 0.3f, 0.0f));
  Collector base(ToyConfig(1), 0), other_actor(ToyConfig(1), 1), other_seed(ToyConfig(1, 8), 0);
  const std::string reference = StepAll(base, policy, 10, 0).SerializeAsString();
  EXPECT_NE(StepAll(other_actor, policy, 10, 0).SerializeAsString(), reference);
  EXPECT_NE(StepAll(other_seed, policy, 10, 0).SerializeAsString(), reference);
}

TEST(CollectorTest, EpisodeSeedsComeFromTheEnvironmentStreamOfEachIndex) {
  const config::RunConfig config = ToyConfig(2);
  EigenPolicy policy(HeadBiasWeights(2, 1, 0.0f, 0.0f));
  Collector collector(config, /*actor_id=*/3);
  const msg::TransitionBatch out = StepAll(collector, policy, 1, 0);
  for (int i = 0; i < 2; ++i) {
    Rng seeds(DeriveSeed(config.seed(), SeedRole::kEnvironment, /*actor_id=*/3, i));
    DoubleIntegrator env(config.env());
    float obs[2];
    env.Reset(seeds.NextU64(), obs);
    EXPECT_EQ(out.obs(2 * i), obs[0]) << i;
    EXPECT_EQ(out.obs(2 * i + 1), obs[1]) << i;
  }
}

TEST(CollectorTest, WarmUpActsUniformlyFromThePolicyStreamAndRecordsThePolicysMean) {
  const config::RunConfig config = ToyConfig(1);
  EigenPolicy policy(HeadBiasWeights(2, 1, /*mu_bias=*/0.5f, /*log_std_bias=*/-20.0f));
  Collector collector(config, /*actor_id=*/2);
  const msg::TransitionBatch out = StepAll(collector, policy, 2000, /*uniform=*/1);
  Rng expected(DeriveSeed(config.seed(), SeedRole::kActorPolicy, /*actor_id=*/2));
  float low = 1, high = -1;
  double sum = 0;
  for (int i = 0; i < 2000; ++i) {
    ASSERT_EQ(out.action(i), static_cast<float>(expected.Uniform(-1.0, 1.0))) << i;
    EXPECT_FLOAT_EQ(out.mean_action(i), std::tanh(0.5f));
    low = std::min(low, out.action(i));
    high = std::max(high, out.action(i));
    sum += out.action(i);
  }
  EXPECT_LT(low, -0.99f);
  EXPECT_GT(high, 0.99f);
  EXPECT_NEAR(sum / 2000, 0.0, 0.05);
}

TEST(CollectorTest, AfterWarmUpSamplesTanhOfTheGaussian) {
  const config::RunConfig config = ToyConfig(1);
  EigenPolicy policy(HeadBiasWeights(2, 1, /*mu_bias=*/0.5f, /*log_std_bias=*/std::log(0.2f)));
  Collector collector(config, /*actor_id=*/0);
  const msg::TransitionBatch out = StepAll(collector, policy, 50, /*uniform=*/0);
  Rng noise(DeriveSeed(config.seed(), SeedRole::kActorPolicy, 0));
  for (int i = 0; i < 50; ++i) {
    const float expected = std::tanh(0.5f + 0.2f * static_cast<float>(noise.Normal()));
    EXPECT_NEAR(out.action(i), expected, 1e-6) << i;
    EXPECT_FLOAT_EQ(out.mean_action(i), std::tanh(0.5f));
  }
}

TEST(CollectorTest, WarmUpCoversOnlyTheFirstSteppedEnvironments) {
  EigenPolicy policy(HeadBiasWeights(2, 1, /*mu_bias=*/0.5f, /*log_std_bias=*/-20.0f));
  Collector collector(ToyConfig(3), 0);
  msg::TransitionBatch out;
  std::vector<msg::EpisodeSummary> ended;
  collector.Step(policy, /*count=*/3, /*uniform=*/2, out, ended);
  ASSERT_EQ(out.count(), 3u);
  EXPECT_NE(out.action(0), out.mean_action(0));
  EXPECT_NE(out.action(1), out.mean_action(1));
  EXPECT_FLOAT_EQ(out.action(2), out.mean_action(2)) << "std e^-20: the sample is the mean";
}

TEST(CollectorTest, TransitionsCarryTheirEnvironmentEpisodeStepAndVersion) {
  config::RunConfig config = ToyConfig(2);
  config.mutable_env()->set_max_episode_steps(4);
  EigenPolicy policy(HeadBiasWeights(2, 1, 0.0f, 0.0f, /*version=*/5));
  Collector collector(config, 0);
  const msg::TransitionBatch out = StepAll(collector, policy, 6, 0);
  ASSERT_EQ(out.count(), 12u);
  for (int t = 0; t < 12; ++t) {
    const int env = t % 2, step = t / 2;
    EXPECT_EQ(out.env_index(t), static_cast<uint32_t>(env)) << t;
    // Episodes numbered in the order they start: 0 and 1 first, then 2 and 3 after 4 steps.
    EXPECT_EQ(out.episode_id(t), static_cast<uint64_t>(step < 4 ? env : 2 + env)) << t;
    EXPECT_EQ(out.step_in_episode(t), static_cast<uint32_t>(step % 4)) << t;
    EXPECT_EQ(out.policy_version(t), 5u);
    EXPECT_EQ(out.truncated(t), step == 3) << t;
    EXPECT_EQ(out.blame(t), 1.0f) << "the toy has no failures";
    if (step % 4 != 3 && t + 2 < 12) {
      EXPECT_EQ(out.next_obs(2 * t), out.obs(2 * (t + 2))) << "next_obs is the next obs";
      EXPECT_EQ(out.next_obs(2 * t + 1), out.obs(2 * (t + 2) + 1));
    }
  }
  EXPECT_EQ(collector.steps(), 12u);
}

TEST(CollectorTest, EndedEpisodeIsSummarised) {
  config::RunConfig config = ToyConfig(1);
  config.mutable_env()->set_max_episode_steps(7);
  EigenPolicy policy(HeadBiasWeights(2, 1, 0.0f, 0.0f, /*version=*/3));
  Collector collector(config, /*actor_id=*/0);
  collector.ResumeAt(100);
  std::vector<msg::EpisodeSummary> summaries;
  const msg::TransitionBatch out = StepAll(collector, policy, 7, 0, &summaries);
  ASSERT_EQ(summaries.size(), 1u);
  const msg::EpisodeSummary& summary = summaries[0];
  double train_return = 0;
  for (float reward : out.reward()) train_return += reward;
  EXPECT_EQ(summary.length(), 7u);
  EXPECT_DOUBLE_EQ(summary.train_return(), train_return);
  EXPECT_DOUBLE_EQ(summary.score(), -7.0) << "the toy's score: minus the steps taken";
  EXPECT_TRUE(summary.truncated());
  EXPECT_FALSE(summary.terminated());
  EXPECT_EQ(summary.failure(), msg::FAILURE_NONE);
  EXPECT_EQ(summary.policy_version(), 3u);
  EXPECT_EQ(summary.total_steps(), 107u);
  EXPECT_EQ(summary.episode_id(), 0u);
}

TEST(CollectorTest, StepOfFewerThanAllEnvironmentsGoesRoundRobin) {
  EigenPolicy policy(HeadBiasWeights(2, 1, 0.0f, 0.0f));
  Collector collector(ToyConfig(3), 0);
  msg::TransitionBatch out;
  std::vector<msg::EpisodeSummary> ended;
  collector.Step(policy, 2, 0, out, ended);
  collector.Step(policy, 2, 0, out, ended);
  collector.Step(policy, 3, 0, out, ended);
  const std::vector<uint32_t> expected = {0, 1, 2, 0, 1, 2, 0};
  ASSERT_EQ(out.count(), expected.size());
  for (size_t i = 0; i < expected.size(); ++i) EXPECT_EQ(out.env_index(i), expected[i]) << i;
  EXPECT_EQ(collector.steps(), 7u);
}

TEST(CollectorTest, FailedEpisodeOfAnEnvironmentWithFailuresIsBlamed) {
  config::RunConfig config = ToyConfig(1);
  config.mutable_actor()->set_blame_history(3);
  std::vector<std::unique_ptr<Env>> envs;
  envs.push_back(std::make_unique<ScriptedEnv>(/*length=*/5, ScriptedEnv::Ending::kCrash,
                                               /*has_failures=*/true, /*act_dim=*/1));
  Collector collector(std::move(envs), config, 0);
  EigenPolicy policy(HeadBiasWeights(1, 1, /*mu_bias=*/2.0f, 0.0f));  // tanh(2) = 0.964
  msg::TransitionBatch out;
  std::vector<msg::EpisodeSummary> ended;
  for (int i = 0; i < 4; ++i) collector.Step(policy, 1, 0, out, ended);
  EXPECT_EQ(out.count(), 1u);
  EXPECT_EQ(collector.held(), 3);
  collector.Step(policy, 1, 0, out, ended);
  ASSERT_EQ(ended.size(), 1u);
  EXPECT_EQ(ended[0].failure(), msg::FAILURE_CRASH);
  const std::vector<float> expected = {0, 0, 1, 1, 1};
  ASSERT_EQ(out.count(), 5u);
  for (int i = 0; i < 5; ++i) EXPECT_EQ(out.blame(i), expected[i]) << i;
  EXPECT_EQ(collector.held(), 0);
}

TEST(CollectorTest, ReleaseHeldSendsUnfinishedEpisodesWithBlameZero) {
  config::RunConfig config = ToyConfig(1);
  std::vector<std::unique_ptr<Env>> envs;
  envs.push_back(std::make_unique<ScriptedEnv>(50, ScriptedEnv::Ending::kCrash, true, 1));
  Collector collector(std::move(envs), config, 0);
  EigenPolicy policy(HeadBiasWeights(1, 1, 2.0f, 0.0f));
  msg::TransitionBatch out;
  std::vector<msg::EpisodeSummary> ended;
  for (int i = 0; i < 10; ++i) collector.Step(policy, 1, 0, out, ended);
  EXPECT_EQ(out.count(), 0u);
  collector.ReleaseHeld(out);
  EXPECT_EQ(out.count(), 10u);
  for (float blame : out.blame()) EXPECT_EQ(blame, 0.0f);
}

// A walk that crashes after `length` steps, deterministic given (seed, actions) and unable to
// save its state, like the driving environment. With `drifts`, each Reset also moves the start
// by the resets this instance has done: not deterministic given (seed, actions).
class WalkEnv : public Env {
 public:
  WalkEnv(int length, bool drifts) : length_(length), drifts_(drifts) {
    spec_ = {"walk", /*obs_dim=*/3, /*act_dim=*/2, /*max_episode_steps=*/length,
             /*has_failures=*/true};
  }
  const EnvSpec& spec() const override { return spec_; }
  int EvaluationEpisodes() const override { return 0; }
  void ResetEvaluation(int index, float* obs) override { Reset(/*seed=*/index, obs); }
  void Reset(uint64_t seed, float* obs) override {
    state_ = {static_cast<float>(seed % 1000) / 1000.0f, 0, 0};
    if (drifts_) state_[0] += 0.5f * static_cast<float>(resets_);
    ++resets_;
    std::copy(state_.begin(), state_.end(), obs);
  }
  StepResult Step(const float* action, float* next_obs) override {
    state_[0] += 0.1f * action[0];
    state_[1] += 0.1f * action[1];
    state_[2] += 1;
    std::copy(state_.begin(), state_.end(), next_obs);
    StepResult result;
    result.reward = -state_[0] * state_[0];
    result.score = state_[1];
    if (state_[2] >= static_cast<float>(length_)) {
      result.terminated = true;
      result.failure = msg::FAILURE_CRASH;
    }
    return result;
  }

 private:
  std::vector<float> state_;  // position x, y and the step
  int resets_ = 0;
  EnvSpec spec_;
  int length_;
  bool drifts_;
};

constexpr int kWalkLength = 30;

// Two walks with blame windows of 5.
Collector WalkCollector(bool drifts) {
  config::RunConfig config = ToyConfig(2);
  config.mutable_actor()->set_blame_history(5);
  std::vector<std::unique_ptr<Env>> envs;
  for (int i = 0; i < 2; ++i) envs.push_back(std::make_unique<WalkEnv>(kWalkLength, drifts));
  return Collector(std::move(envs), config, /*actor_id=*/0);
}

// `collector` after 8 steps of both walks and one of the first: mid-episode, windows full.
Collector::State SavedMidEpisode(Collector& collector, EigenPolicy& policy) {
  StepAll(collector, policy, /*steps=*/8, /*uniform=*/2);
  msg::TransitionBatch out;
  std::vector<msg::EpisodeSummary> ended;
  collector.Step(policy, 1, 0, out, ended);
  EXPECT_EQ(collector.held(), 10);
  // Through the state file's message, as a resumed actor reads it.
  state::ActorState saved;
  CollectorStateToProto(collector.SaveState(), &saved);
  state::ActorState read;
  EXPECT_TRUE(read.ParseFromString(saved.SerializeAsString()));
  return CollectorStateFromProto(read);
}

std::string Serialized(const std::vector<msg::EpisodeSummary>& summaries) {
  std::string all;
  for (const msg::EpisodeSummary& summary : summaries) all += summary.SerializeAsString();
  return all;
}

TEST(CollectorTest, ARestoredCollectorReplaysEpisodesItCannotSaveAndSendsTheHeldAsTheOriginal) {
  EigenPolicy policy(HeadBiasWeights(3, 2, /*mu_bias=*/2.0f, /*log_std_bias=*/-1.0f));
  Collector original = WalkCollector(/*drifts=*/false);
  const Collector::State state = SavedMidEpisode(original, policy);
  ASSERT_TRUE(state.envs[0].episode.has_value()) << "the walk cannot save its state";
  EXPECT_EQ(state.envs[0].episode->actions.size(), 9u * 2);
  EXPECT_EQ(state.envs[1].held.size(), 5u);

  Collector restored = WalkCollector(/*drifts=*/false);
  msg::TransitionBatch released;
  EXPECT_EQ(restored.RestoreState(state, released), 0) << "every episode continues";
  EXPECT_EQ(released.count(), 0u);
  EXPECT_EQ(restored.held(), 10);
  EXPECT_EQ(restored.steps(), original.steps());

  // Past the episodes' crashes, which blame what the windows held.
  std::vector<msg::EpisodeSummary> original_ended, restored_ended;
  const msg::TransitionBatch from_original = StepAll(original, policy, 60, 0, &original_ended);
  const msg::TransitionBatch from_restored = StepAll(restored, policy, 60, 0, &restored_ended);
  ASSERT_EQ(original_ended.size(), 4u);
  EXPECT_EQ(from_restored.SerializeAsString(), from_original.SerializeAsString());
  EXPECT_EQ(Serialized(restored_ended), Serialized(original_ended));
  float blamed = 0;
  for (float blame : from_original.blame()) blamed += blame;
  EXPECT_GT(blamed, 0) << "the crashes blamed transitions in the band";
  // And a second save of the restored collector replays too.
  msg::TransitionBatch ignored;
  Collector again = WalkCollector(/*drifts=*/false);
  EXPECT_EQ(again.RestoreState(restored.SaveState(), ignored), 0);
}

TEST(CollectorTest, AnEpisodeThatDoesNotReplayToTheSavedObservationStartsAfreshAndReleasesItsHeld) {
  EigenPolicy policy(HeadBiasWeights(3, 2, 2.0f, -1.0f));
  Collector original = WalkCollector(/*drifts=*/true);
  const Collector::State state = SavedMidEpisode(original, policy);

  Collector restored = WalkCollector(/*drifts=*/true);
  msg::TransitionBatch released;
  EXPECT_EQ(restored.RestoreState(state, released), 2) << "both walks start afresh";
  ASSERT_EQ(released.count(), 10u);
  for (float blame : released.blame()) EXPECT_EQ(blame, 0.0f) << "cut short, not failed";
  EXPECT_EQ(released.episode_id(0), state.envs[0].episode_id);
  EXPECT_EQ(restored.held(), 0);
  const msg::TransitionBatch next = StepAll(restored, policy, 1, 0);
  for (uint64_t episode : next.episode_id()) EXPECT_GE(episode, state.next_episode_id);
  EXPECT_EQ(restored.SaveState().envs[0].step_in_episode, 1u);
}

TEST(CollectorTest, AStateWithoutTheEpisodeLogStartsFreshEpisodesAsBefore) {
  EigenPolicy policy(HeadBiasWeights(3, 2, 2.0f, -1.0f));
  Collector original = WalkCollector(/*drifts=*/false);
  Collector::State state = SavedMidEpisode(original, policy);
  // What a state written before episodes were replayed holds: the windows were sent.
  for (Collector::EnvState& env : state.envs) {
    env.episode.reset();
    env.held.clear();
  }
  Collector restored = WalkCollector(/*drifts=*/false);
  msg::TransitionBatch released;
  EXPECT_EQ(restored.RestoreState(state, released), 2);
  EXPECT_EQ(released.count(), 0u);
  EXPECT_EQ(restored.steps(), original.steps());
}

TEST(CollectorTest, RefusesAStateWhoseHeldTransitionsDoNotFitWithNothingChanged) {
  EigenPolicy policy(HeadBiasWeights(3, 2, 2.0f, -1.0f));
  Collector original = WalkCollector(/*drifts=*/false);
  Collector::State state = SavedMidEpisode(original, policy);
  state.envs[1].held.push_back(state.envs[1].held.back());  // 6 in a window of 5
  Collector restored = WalkCollector(/*drifts=*/false);
  msg::TransitionBatch released;
  EXPECT_THROW(restored.RestoreState(state, released), std::invalid_argument);
  EXPECT_EQ(restored.steps(), 0u);

  state::ActorState saved;
  CollectorStateToProto(original.SaveState(), &saved);
  saved.mutable_envs(0)->mutable_held()->mutable_obs()->RemoveLast();
  try {
    CollectorStateFromProto(saved);
    ADD_FAILURE() << "a truncated held batch was read";
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("envs[0].held"), std::string::npos) << error.what();
  }
}

TEST(CollectorTest, RejectsPolicyOfOtherSpaces) {
  Collector collector(ToyConfig(1), 0);
  EigenPolicy policy(HeadBiasWeights(/*obs_dim=*/3, /*act_dim=*/1, 0.0f, 0.0f));
  msg::TransitionBatch out;
  std::vector<msg::EpisodeSummary> ended;
  EXPECT_THROW(collector.Step(policy, 1, 0, out, ended), std::invalid_argument);
  EXPECT_EQ(collector.steps(), 0u);
}

TEST(CollectorTest, RejectsCountsOutOfRange) {
  Collector collector(ToyConfig(2), 0);
  EigenPolicy policy(HeadBiasWeights(2, 1, 0.0f, 0.0f));
  msg::TransitionBatch out;
  std::vector<msg::EpisodeSummary> ended;
  EXPECT_THROW(collector.Step(policy, 0, 0, out, ended), std::invalid_argument);
  EXPECT_THROW(collector.Step(policy, 3, 0, out, ended), std::invalid_argument);
  EXPECT_THROW(collector.Step(policy, 1, 2, out, ended), std::invalid_argument);
}

TEST(CollectorTest, RejectsConfigWhoseSpacesDisagreeWithTheEnvironment) {
  config::RunConfig config = ToyConfig(1);
  config.mutable_env()->set_obs_dim(3);
  config.mutable_env()->set_act_dim(1);
  EXPECT_THROW(Collector(config, 0), std::invalid_argument);
}

TEST(CollectorTest, RejectsUnknownEnvironment) {
  config::RunConfig config = ToyConfig(1);
  config.mutable_env()->set_name("pong");
  try {
    Collector collector(config, 0);
    ADD_FAILURE() << "accepted an unknown environment";
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("unknown environment 'pong'"), std::string::npos)
        << error.what();
    EXPECT_NE(std::string(error.what()).find("double_integrator"), std::string::npos);
  }
}

}  // namespace
}  // namespace unthrottle::actors
