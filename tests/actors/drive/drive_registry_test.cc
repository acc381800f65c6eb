// "drive" through the actor's environment registry and its vectorised collector.

#include <gtest/gtest.h>

#include <set>
#include <vector>

#include "actors/collector.h"
#include "actors/env.h"
#include "tests/actors/policy_test_util.h"

namespace unthrottle::actors {
namespace {

TEST(DriveRegistryTest, MakeEnvBuildsTheDriveEnvironment) {
  config::EnvConfig config;
  config.set_name("drive");
  config.mutable_drive()->set_num_others(4);
  const auto env = MakeEnv(config);
  EXPECT_EQ(env->spec().name, "drive");
  EXPECT_EQ(env->spec().obs_dim, 275);
  EXPECT_EQ(env->spec().act_dim, 2);
  EXPECT_TRUE(env->spec().has_failures);
  std::vector<float> obs(275);
  env->Reset(1, obs.data());
  const float action[2] = {0.0f, 1.0f};
  const StepResult r = env->Step(action, obs.data());
  EXPECT_FALSE(r.terminated);
}

// K = 4 driving environments in one actor with a policy that steers left at speed: episodes
// end in failures that carry their kind.
TEST(DriveRegistryTest, CollectorStepsFourDriveEnvironments) {
  config::RunConfig config;
  config.set_seed(3);
  config.mutable_env()->set_name("drive");
  config.mutable_env()->mutable_drive()->set_num_scenarios(20);
  config.mutable_actor()->set_envs_per_actor(4);
  Collector collector(config, /*actor_id=*/0);
  ASSERT_EQ(collector.num_envs(), 4);
  EXPECT_EQ(collector.spec().obs_dim, 259);
  EigenPolicy policy(HeadBiasWeights(259, 2, /*mu_bias=*/0.8f, /*log_std_bias=*/-3.0f));
  msg::TransitionBatch out;
  std::vector<msg::EpisodeSummary> ended, all;
  for (int i = 0; i < 400; ++i) {
    collector.Step(policy, 4, /*uniform=*/0, out, ended);
    all.insert(all.end(), ended.begin(), ended.end());
  }
  ASSERT_FALSE(all.empty());
  std::set<int> kinds;
  for (const auto& summary : all) kinds.insert(summary.failure());
  EXPECT_TRUE(kinds.count(msg::FAILURE_OUT_OF_ROAD) || kinds.count(msg::FAILURE_CRASH));
  EXPECT_EQ(kinds.count(msg::FAILURE_NONE), 0u);
  EXPECT_EQ(collector.steps(), 1600u);
}

}  // namespace
}  // namespace unthrottle::actors
