#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <stdexcept>
#include <vector>

#include "actors/envs/toy/double_integrator.h"
#include "actors/envs/toy/reference_controller.h"
#include "actors/evaluation.h"

namespace unthrottle::actors {
namespace {

EnvFactory Toy(int step_limit = 0) {
  return [step_limit] {
    config::EnvConfig config;
    config.set_max_episode_steps(step_limit);
    return std::make_unique<DoubleIntegrator>(config);
  };
}

// The index of a grid start in the evaluation set, from its observation.
int GridIndex(const float* obs) {
  const int cell =
      static_cast<int>(std::lround((obs[0] + 1) * 4) * 5 + std::lround((obs[1] + 0.5) * 4));
  return cell < 22 ? cell : cell - 1;
}

TEST(EvaluationTest, ComputesActionStatisticsOverEveryAction) {
  // One step per episode; episode k acts with |a| = k / 43, so the 44 values are evenly
  // spaced: mean 0.5, five of them >= 0.9, and the interpolated 95th percentile is 0.95
  // (nearest rank would give 41/43, the lower order statistic 40/43).
  const auto metrics = Evaluate(Toy(/*step_limit=*/1), [](const float* obs, int n, float* a) {
    for (int i = 0; i < n; ++i) a[i] = -GridIndex(&obs[2 * i]) / 43.0f;
  });
  EXPECT_DOUBLE_EQ(metrics.at("return"), -1.0);
  EXPECT_DOUBLE_EQ(metrics.at("reach_rate"), 0.0);
  EXPECT_NEAR(metrics.at("mean_abs_action"), 0.5, 1e-7);
  EXPECT_DOUBLE_EQ(metrics.at("sat_frac"), 5.0 / 44);
  EXPECT_NEAR(metrics.at("p95_abs_action"), 0.95, 1e-7);
  EXPECT_EQ(metrics.count("collision_rate"), 0u);
}

TEST(EvaluationTest, ClipsActionsBeforeMeasuringThem) {
  const auto metrics = Evaluate(Toy(/*step_limit=*/3), [](const float*, int n, float* a) {
    for (int i = 0; i < n; ++i) a[i] = 4.0f;
  });
  EXPECT_DOUBLE_EQ(metrics.at("mean_abs_action"), 1.0);
  EXPECT_DOUBLE_EQ(metrics.at("sat_frac"), 1.0);
  EXPECT_DOUBLE_EQ(metrics.at("p95_abs_action"), 1.0);
}

TEST(EvaluationTest, MatchesEpisodeByEpisodeRollout) {
  const BatchPolicy law = SwitchingPolicy(0.7);
  double steps = 0, reached = 0, abs_sum = 0;
  DoubleIntegrator env{config::EnvConfig()};
  for (int i = 0; i < env.EvaluationEpisodes(); ++i) {
    float obs[2], action;
    env.ResetEvaluation(i, obs);
    StepResult result;
    do {
      law(obs, 1, &action);
      abs_sum += std::abs(action);
      result = env.Step(&action, obs);
      ++steps;
    } while (!result.terminated && !result.truncated);
    reached += result.terminated;
  }
  const auto metrics = Evaluate(Toy(), law);
  EXPECT_DOUBLE_EQ(metrics.at("return"), -steps / 44);
  EXPECT_DOUBLE_EQ(metrics.at("reach_rate"), reached / 44);
  EXPECT_NEAR(metrics.at("mean_abs_action"), abs_sum / steps, 1e-9);
}

TEST(EvaluationTest, CallsThePolicyOncePerStepOnRunningEpisodes) {
  std::vector<int> batch_sizes;
  const BatchPolicy law = SwitchingPolicy(1.0);
  const auto metrics = Evaluate(Toy(), [&](const float* obs, int n, float* a) {
    batch_sizes.push_back(n);
    law(obs, n, a);
  });
  ASSERT_FALSE(batch_sizes.empty());
  EXPECT_EQ(batch_sizes.front(), 44);
  int total = 0;
  for (std::size_t t = 0; t < batch_sizes.size(); ++t) {
    if (t > 0) {
      EXPECT_LE(batch_sizes[t], batch_sizes[t - 1]);
    }
    total += batch_sizes[t];
  }
  EXPECT_DOUBLE_EQ(metrics.at("return"), -total / 44.0);
}

TEST(EvaluationTest, RejectsNonFiniteAction) {
  try {
    Evaluate(Toy(), [](const float*, int n, float* a) {
      for (int i = 0; i < n; ++i) a[i] = i == 3 ? std::nanf("") : 0.0f;
    });
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("episode 3 at step 0"), std::string::npos)
        << error.what();
  }
}

// An environment with failures whose outcome is fixed by the evaluation index: episode i
// ends after one step as a crash (i % 4 == 0), out of road (1), success (2) or time-out (3).
class ScriptedOutcomes : public Env {
 public:
  const EnvSpec& spec() const override { return spec_; }
  void Reset(uint64_t, float* obs) override { ResetEvaluation(0, obs); }
  StepResult Step(const float*, float* next_obs) override {
    next_obs[0] = 0;
    StepResult result;
    result.score = index_;
    result.terminated = index_ % 4 != 3;
    result.truncated = index_ % 4 == 3;
    if (index_ % 4 == 0) result.failure = msg::FAILURE_CRASH;
    if (index_ % 4 == 1) result.failure = msg::FAILURE_OUT_OF_ROAD;
    return result;
  }
  int EvaluationEpisodes() const override { return 8; }
  void ResetEvaluation(int index, float* obs) override {
    index_ = index;
    obs[0] = 0;
  }

 private:
  EnvSpec spec_{"scripted", /*obs_dim=*/1, /*act_dim=*/1, /*max_episode_steps=*/1,
                /*has_failures=*/true};
  int index_ = 0;
};

TEST(EvaluationTest, CountsFailureKindsForEnvironmentsWithFailures) {
  const auto metrics = Evaluate([] { return std::make_unique<ScriptedOutcomes>(); },
                                [](const float*, int n, float* a) {
                                  for (int i = 0; i < n; ++i) a[i] = 0;
                                });
  EXPECT_DOUBLE_EQ(metrics.at("return"), 3.5);  // mean of 0..7
  EXPECT_DOUBLE_EQ(metrics.at("collision_rate"), 0.25);
  EXPECT_DOUBLE_EQ(metrics.at("out_of_road_rate"), 0.25);
  EXPECT_DOUBLE_EQ(metrics.at("success_rate"), 0.25);
  EXPECT_DOUBLE_EQ(metrics.at("reach_rate"), 0.25);
}

}  // namespace
}  // namespace unthrottle::actors
