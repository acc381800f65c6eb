// unthrottle-drive-render's checkpoint policy: the actor read from a learner checkpoint file
// acts exactly as the learner's exported policy, the weights the held-out evaluator runs.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <vector>

#include "actors/envs/drive/drive_env.h"
#include "actors/policy/eigen_policy.h"
#include "learner/backend.h"
#include "learner/checkpoint_file.h"

namespace unthrottle::drive {
namespace {

std::filesystem::path TempFile(const char* name) {
  return std::filesystem::temp_directory_path() /
         (std::string(name) + "_" +
          std::to_string(::testing::UnitTest::GetInstance()->random_seed()));
}

TEST(DriveRenderCheckpointTest, ActorFromCheckpointFileActsAsTheExportedPolicy) {
  config::EnvConfig env_config;
  env_config.set_name("drive");
  env_config.mutable_drive()->set_traffic_density(0.1);
  actors::DriveEnv env(env_config);
  const int obs_dim = env.spec().obs_dim, act_dim = env.spec().act_dim;
  config::SacConfig sac;
  sac.add_hidden(32);
  sac.add_hidden(16);
  const auto backend = learner::MakeLearnerBackend(obs_dim, act_dim, sac, /*run_seed=*/7);
  const auto path = TempFile("drive_render_checkpoint");
  {
    std::ofstream out(path, std::ios::binary);
    ASSERT_TRUE(backend->SaveCheckpoint().SerializeToOstream(&out));
  }
  actors::EigenPolicy from_file(learner::ActingPolicy(learner::ReadCheckpointFile(path)));
  actors::EigenPolicy exported(backend->ExportPolicy(/*version=*/0));
  std::filesystem::remove(path);

  // Observations along a short episode, so that the comparison covers varied inputs.
  std::vector<float> obs(obs_dim);
  env.ResetScenario(3, obs.data());
  for (int step = 0; step < 20; ++step) {
    float a[2], a_mean[2], b[2], b_mean[2];
    from_file.Act(obs.data(), 1, nullptr, a, a_mean);
    exported.Act(obs.data(), 1, nullptr, b, b_mean);
    ASSERT_EQ(a[0], b[0]) << "step " << step;
    ASSERT_EQ(a[1], b[1]) << "step " << step;
    const auto result = env.Step(a, obs.data());
    if (result.terminated || result.truncated) break;
  }
}

TEST(DriveRenderCheckpointTest, MissingOrForeignFileIsNamed) {
  EXPECT_THROW(
      {
        try {
          learner::ReadCheckpointFile("/nonexistent/learner.ckpt");
        } catch (const std::runtime_error& e) {
          EXPECT_NE(std::string(e.what()).find("/nonexistent/learner.ckpt"), std::string::npos);
          throw;
        }
      },
      std::runtime_error);
  ckpt::Checkpoint critics_only;
  critics_only.add_parameters()->set_name("critic1.out.weight");
  EXPECT_THROW(learner::ActingPolicy(critics_only), std::invalid_argument);
}

}  // namespace
}  // namespace unthrottle::drive
