// The Env contract of "drive": scenario sets, determinism, configuration errors.

#include "actors/envs/drive/drive_env.h"

#include <google/protobuf/text_format.h>
#include <gtest/gtest.h>

#include <fstream>
#include <set>
#include <sstream>
#include <vector>

#include "common/seeding.h"
#include "drive_test_util.h"

namespace unthrottle::actors {
namespace {

std::vector<float> Rollout(DriveEnv& env, uint64_t seed, int steps, std::vector<float>* rewards) {
  std::vector<float> trace(env.spec().obs_dim);
  env.Reset(seed, trace.data());
  Rng rng(99);
  std::vector<float> obs(env.spec().obs_dim);
  for (int i = 0; i < steps; ++i) {
    const float action[2] = {static_cast<float>(rng.Uniform(-0.2, 0.2)),
                             static_cast<float>(rng.Uniform(0.0, 1.0))};
    const StepResult r = env.Step(action, obs.data());
    rewards->push_back(r.reward);
    trace.insert(trace.end(), obs.begin(), obs.end());
    if (r.terminated || r.truncated) break;
  }
  return trace;
}

TEST(DriveEnvTest, SameSeedGivesTheSameEpisode) {
  config::EnvConfig config = drive_test::DriveConfig("3", 0.3);
  config.mutable_drive()->set_num_scenarios(100);
  config.mutable_drive()->set_num_others(4);
  DriveEnv a(config), b(config);
  std::vector<float> ra, rb;
  const std::vector<float> ta = Rollout(a, 17, 300, &ra);
  const std::vector<float> tb = Rollout(b, 17, 300, &rb);
  EXPECT_EQ(ta, tb);
  EXPECT_EQ(ra, rb);
  // And again on an environment that has run other episodes in between.
  std::vector<float> rc;
  Rollout(a, 3, 50, &rc);
  rc.clear();
  EXPECT_EQ(Rollout(a, 17, 300, &rc), ta);
}

TEST(DriveEnvTest, ResetDrawsScenariosFromTheTrainingBlock) {
  config::EnvConfig config = drive_test::DriveConfig("3", 0.1);
  config.mutable_drive()->set_start_seed(1000);
  config.mutable_drive()->set_num_scenarios(5);
  DriveEnv env(config);
  std::vector<float> obs(env.spec().obs_dim);
  std::set<uint64_t> seen;
  for (uint64_t seed = 0; seed < 100; ++seed) {
    env.Reset(seed, obs.data());
    seen.insert(env.scenario_seed());
  }
  EXPECT_EQ(seen, (std::set<uint64_t>{1000, 1001, 1002, 1003, 1004}));
}

TEST(DriveEnvTest, DefaultTrainingSetIsScenarioZeroOnly) {
  DriveEnv env(config::EnvConfig{});
  std::vector<float> obs(env.spec().obs_dim);
  for (uint64_t seed = 0; seed < 10; ++seed) {
    env.Reset(seed, obs.data());
    EXPECT_EQ(env.scenario_seed(), 0u);
  }
}

TEST(DriveEnvTest, EvaluationUsesTheHeldOutBlock) {
  config::EnvConfig config = drive_test::DriveConfig("3", 0.1);
  config.mutable_drive()->set_eval_start_seed(500);
  config.mutable_drive()->set_eval_num_scenarios(7);
  DriveEnv env(config);
  std::vector<float> obs(env.spec().obs_dim);
  ASSERT_EQ(env.EvaluationEpisodes(), 7);
  for (int i = 0; i < 7; ++i) {
    env.ResetEvaluation(i, obs.data());
    EXPECT_EQ(env.scenario_seed(), 500u + i);
  }
  EXPECT_THROW(env.ResetEvaluation(7, obs.data()), std::out_of_range);
  EXPECT_THROW(env.ResetEvaluation(-1, obs.data()), std::out_of_range);
}

TEST(DriveEnvTest, RejectsBadConfigurationsNamingTheField) {
  auto message = [](const config::EnvConfig& config) -> std::string {
    try {
      DriveEnv env(config);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "";
  };
  config::EnvConfig overlap = drive_test::DriveConfig("3", 0.1);
  overlap.mutable_drive()->set_start_seed(0);
  overlap.mutable_drive()->set_num_scenarios(1000);
  overlap.mutable_drive()->set_eval_start_seed(900);
  EXPECT_NE(message(overlap).find("env.drive.eval_start_seed"), std::string::npos);
  config::EnvConfig density = drive_test::DriveConfig("3", -0.1);
  EXPECT_NE(message(density).find("env.drive.traffic_density"), std::string::npos);
  config::EnvConfig score = drive_test::DriveConfig("3", 0.1);
  score.mutable_drive()->set_score("speed");
  EXPECT_NE(message(score).find("env.drive.score"), std::string::npos);
  EXPECT_NE(message(drive_test::DriveConfig("CZ", 0.1)).find("drive.map"), std::string::npos);
  config::EnvConfig steps = drive_test::DriveConfig("3", 0.1);
  steps.set_max_episode_steps(-1);
  EXPECT_NE(message(steps).find("env.max_episode_steps"), std::string::npos);
}

TEST(DriveEnvTest, MaxEpisodeStepsOverridesTheHorizon) {
  config::EnvConfig config = drive_test::DriveConfig("S", 0.0);
  config.set_max_episode_steps(20);
  DriveEnv env(config);
  EXPECT_EQ(env.spec().max_episode_steps, 20);
  std::vector<float> obs(env.spec().obs_dim);
  env.Reset(0, obs.data());
  const float brake[2] = {0.0f, -1.0f};
  StepResult r;
  for (int i = 0; i < 20; ++i) r = env.Step(brake, obs.data());
  EXPECT_TRUE(r.truncated);
}

TEST(DriveEnvTest, ScoreIsTheRewardOrSuccess) {
  config::EnvConfig config = drive_test::DriveConfig("S", 0.0);
  DriveEnv by_reward(config);
  config.mutable_drive()->set_score("success");
  DriveEnv by_success(config);
  std::vector<float> obs(by_reward.spec().obs_dim);
  by_reward.Reset(0, obs.data());
  by_success.Reset(0, obs.data());
  const float go[2] = {0.0f, 1.0f};
  const StepResult r = by_reward.Step(go, obs.data());
  EXPECT_GT(r.reward, 0.0f);
  EXPECT_FLOAT_EQ(static_cast<float>(r.score), r.reward);
  const StepResult s = by_success.Step(go, obs.data());
  EXPECT_EQ(s.reward, r.reward);
  EXPECT_EQ(s.score, 0.0);  // 1 only on the arriving step
}

TEST(DriveEnvTest, TheExampleRunConfigBuildsTheGeneralisationSplit) {
  std::ifstream in(std::string(UNTHROTTLE_SOURCE_DIR) + "/actors/envs/drive/drive.txtpb");
  ASSERT_TRUE(in) << "actors/envs/drive/drive.txtpb";
  std::stringstream text;
  text << in.rdbuf();
  config::RunConfig run;
  ASSERT_TRUE(google::protobuf::TextFormat::ParseFromString(text.str(), &run));
  DriveEnv env(run.env());
  EXPECT_EQ(env.EvaluationEpisodes(), 50);
  std::vector<float> obs(env.spec().obs_dim);
  env.Reset(5, obs.data());
  EXPECT_GE(env.scenario_seed(), 1000u);
  EXPECT_LT(env.scenario_seed(), 2000u);
  env.ResetEvaluation(3, obs.data());
  EXPECT_EQ(env.scenario_seed(), 3u);
}

}  // namespace
}  // namespace unthrottle::actors
