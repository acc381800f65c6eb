// Pendulum-v1: alignment with Gymnasium's pendulum.py and determinism (EnvPool's two tests
// of an environment). The reference numbers below were computed with Gymnasium's step()
// formulas in numpy (float64 state, float32 action and observation), from the start state
// written beside them.

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

#include "actors/envs/pendulum/pendulum.h"
#include "common/seeding.h"

namespace unthrottle::actors {
namespace {

constexpr double kPi = 3.14159265358979323846;

config::EnvConfig PendulumConfig(double g = 10.0, int max_episode_steps = 0) {
  config::EnvConfig config;
  config.set_name("pendulum");
  config.mutable_pendulum()->set_g(g);
  config.set_max_episode_steps(max_episode_steps);
  return config;
}

TEST(PendulumTest, SpecMatchesPendulumV1) {
  Pendulum env{PendulumConfig()};
  EXPECT_EQ(env.spec().name, "pendulum");
  EXPECT_EQ(env.spec().obs_dim, 3);
  EXPECT_EQ(env.spec().act_dim, 1);
  EXPECT_EQ(env.spec().max_episode_steps, 200);
  EXPECT_FALSE(env.spec().has_failures);
  EXPECT_EQ(env.EvaluationEpisodes(), 10);
  EXPECT_EQ(Pendulum(PendulumConfig(10.0, /*max_episode_steps=*/50)).spec().max_episode_steps, 50);
  EXPECT_EQ(MakeEnv(PendulumConfig())->spec().name, "pendulum");
}

TEST(PendulumTest, RejectsNegativeStepLimitAndNonFiniteGravity) {
  EXPECT_THROW(Pendulum{PendulumConfig(10.0, -1)}, std::invalid_argument);
  EXPECT_THROW(Pendulum{PendulumConfig(std::nan(""))}, std::invalid_argument);
}

TEST(PendulumTest, StartsUniformlyFromTheSeed) {
  // th ~ U[-pi, pi) first, then thdot ~ U[-1, 1), from Rng(seed).
  Pendulum env{PendulumConfig()};
  float obs[3];
  env.Reset(/*seed=*/3, obs);
  Rng rng(3);
  const double th = rng.Uniform(-kPi, kPi);
  const double thdot = rng.Uniform(-1.0, 1.0);
  EXPECT_FLOAT_EQ(obs[0], static_cast<float>(std::cos(th)));
  EXPECT_FLOAT_EQ(obs[1], static_cast<float>(std::sin(th)));
  EXPECT_FLOAT_EQ(obs[2], static_cast<float>(thdot));
  // Seed 3 starts at th = -2.8183138540096131, thdot = 0.29583509239853645.
  EXPECT_NEAR(th, -2.8183138540096131, 1e-15);
  EXPECT_NEAR(thdot, 0.29583509239853645, 1e-15);
}

TEST(PendulumTest, FollowsGymnasiumStepsFromAStart) {
  // From th = -2.8183138540096131, thdot = 0.29583509239853645 (Reset(3)), actions
  // 1, -0.25, 0.6 and 2.5 (clipped to 1) are torques 2, -0.5, 1.2 and 2.
  Pendulum env{PendulumConfig()};
  float obs[3];
  env.Reset(/*seed=*/3, obs);
  struct Expected {
    float action;
    double reward;
    float cos_th, sin_th, thdot;
  };
  const std::vector<Expected> steps = {
      {1.0f, -7.9556448198919636, -0.942367971f, -0.334578246f, 0.357577175f},
      {-0.25f, -7.8554723052905091, -0.94183743f, -0.336068839f, 0.0316434875f},
      {0.6f, -7.8351172428076259, -0.942514479f, -0.334165245f, -0.040408127f},
      {2.5f, -7.8490541151285367, -0.942364573f, -0.334587842f, 0.0089679379f},
  };
  for (size_t i = 0; i < steps.size(); ++i) {
    SCOPED_TRACE("step " + std::to_string(i + 1));
    const StepResult result = env.Step(&steps[i].action, obs);
    EXPECT_NEAR(result.reward, steps[i].reward, 1e-5);  // float32
    EXPECT_NEAR(result.score, steps[i].reward, 1e-12);
    EXPECT_NEAR(obs[0], steps[i].cos_th, 1e-7);
    EXPECT_NEAR(obs[1], steps[i].sin_th, 1e-7);
    EXPECT_NEAR(obs[2], steps[i].thdot, 1e-7);
    EXPECT_FALSE(result.terminated);
    EXPECT_FALSE(result.truncated);
  }
}

TEST(PendulumTest, ClipsSpeedAndWrapsTheAngleInTheReward) {
  // Without gravity full torque adds 3 * 2 * 0.05 = 0.3 rad/s per step: thdot reaches the
  // 8 rad/s cap at step 26 and th (never wrapped itself) turns more than once, which the
  // reward's angle term sees wrapped into [-pi, pi).
  Pendulum env{PendulumConfig(/*g=*/0.0)};
  float obs[3];
  env.Reset(/*seed=*/3, obs);
  double th = -2.8183138540096131, thdot = 0.29583509239853645;
  const float action = 1.0f;
  for (int step = 1; step <= 60; ++step) {
    SCOPED_TRACE("step " + std::to_string(step));
    double wrapped = std::fmod(th + kPi, 2 * kPi);
    if (wrapped < 0) wrapped += 2 * kPi;
    wrapped -= kPi;
    const double reward = -(wrapped * wrapped + 0.1 * thdot * thdot + 0.001 * 4.0);
    thdot = std::min(thdot + 6.0 * 0.05, 8.0);
    th += thdot * 0.05;
    const StepResult result = env.Step(&action, obs);
    ASSERT_NEAR(result.score, reward, 1e-9);
    ASSERT_NEAR(obs[2], thdot, 1e-6);
    ASSERT_NEAR(obs[0], std::cos(th), 1e-6);
  }
  EXPECT_FLOAT_EQ(obs[2], 8.0f);
  EXPECT_GT(th, 3 * kPi);
}

TEST(PendulumTest, AngleNormalizeIsAFlooredModulo) {
  EXPECT_NEAR(Pendulum::AngleNormalize(0.5), 0.5, 1e-15);
  EXPECT_NEAR(Pendulum::AngleNormalize(kPi + 0.5), -kPi + 0.5, 1e-12);
  EXPECT_NEAR(Pendulum::AngleNormalize(-kPi - 0.5), kPi - 0.5, 1e-12);
  EXPECT_NEAR(Pendulum::AngleNormalize(7 * kPi), -kPi, 1e-12);
  EXPECT_NEAR(Pendulum::AngleNormalize(-4 * kPi + 1), 1, 1e-12);
}

TEST(PendulumTest, NeverTerminatesAndTruncatesAtTheStepLimit) {
  Pendulum env{PendulumConfig()};
  float obs[3];
  env.Reset(/*seed=*/11, obs);
  const float action = 0.3f;
  for (int step = 1; step < 200; ++step) {
    const StepResult result = env.Step(&action, obs);
    ASSERT_FALSE(result.terminated);
    ASSERT_FALSE(result.truncated) << "step " << step;
  }
  const StepResult last = env.Step(&action, obs);
  EXPECT_FALSE(last.terminated);
  EXPECT_TRUE(last.truncated);
  EXPECT_EQ(last.failure, msg::FAILURE_NONE);
  EXPECT_THROW(env.Step(&action, obs), std::logic_error);
}

TEST(PendulumTest, RejectsNonFiniteAction) {
  Pendulum env{PendulumConfig()};
  float obs[3];
  env.Reset(1, obs);
  const float action = std::nanf("");
  EXPECT_THROW(env.Step(&action, obs), std::invalid_argument);
}

TEST(PendulumTest, SameSeedAndActionsGiveBitIdenticalTrajectories) {
  Pendulum a{PendulumConfig()}, b{PendulumConfig()}, other{PendulumConfig()};
  float obs_a[3], obs_b[3], obs_other[3];
  a.Reset(42, obs_a);
  b.Reset(42, obs_b);
  other.Reset(43, obs_other);
  EXPECT_NE(obs_a[0], obs_other[0]);
  Rng actions(5);
  for (int step = 0; step < 200; ++step) {
    const float action = static_cast<float>(actions.Uniform(-1.2, 1.2));
    const StepResult ra = a.Step(&action, obs_a);
    const StepResult rb = b.Step(&action, obs_b);
    ASSERT_EQ(ra.reward, rb.reward);
    ASSERT_EQ(ra.score, rb.score);
    ASSERT_EQ(ra.truncated, rb.truncated);
    for (int i = 0; i < 3; ++i) ASSERT_EQ(obs_a[i], obs_b[i]);
  }
}

TEST(PendulumTest, EvaluationEpisodeIStartsWhereResetWithSeedIDoes) {
  Pendulum env{PendulumConfig()};
  float evaluation[3], reset[3];
  for (int i = 0; i < env.EvaluationEpisodes(); ++i) {
    env.ResetEvaluation(i, evaluation);
    env.Reset(static_cast<uint64_t>(i), reset);
    for (int d = 0; d < 3; ++d) EXPECT_EQ(evaluation[d], reset[d]) << "episode " << i;
  }
  EXPECT_THROW(env.ResetEvaluation(10, evaluation), std::out_of_range);
  EXPECT_THROW(env.ResetEvaluation(-1, evaluation), std::out_of_range);
}

TEST(PendulumTest, GravityComesFromTheConfig) {
  // With zero torque one step adds 3 g / (2 l) sin(th) dt to thdot.
  Pendulum weak{PendulumConfig(/*g=*/2.0)}, standard{PendulumConfig()};
  float obs_weak[3], obs_standard[3];
  weak.Reset(9, obs_weak);
  standard.Reset(9, obs_standard);
  const float action = 0.0f;
  weak.Step(&action, obs_weak);
  standard.Step(&action, obs_standard);
  Rng rng(9);
  const double th = rng.Uniform(-kPi, kPi), thdot = rng.Uniform(-1.0, 1.0);
  EXPECT_NEAR(obs_weak[2], thdot + 1.5 * 2.0 * std::sin(th) * 0.05, 1e-6);
  EXPECT_NEAR(obs_standard[2], thdot + 1.5 * 10.0 * std::sin(th) * 0.05, 1e-6);
}

}  // namespace
}  // namespace unthrottle::actors
