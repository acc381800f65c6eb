// Lockstep (one actor, ratio 1, lead 1, lag 0) computes what a single loop computes: the same
// seed and config give bit-identical curves in embedded mode, in process mode, across
// repetitions and across learner thread counts; and the learner ends with bit-identical
// parameters.

#include <gtest/gtest.h>
#include <unistd.h>

#include "actors/env.h"
#include "deploy/launcher.h"
#include "learner/eigen/sac_step.h"
#include "learner/sac_params.h"
#include "tests/deploy/finished_run.h"
#include "tests/deploy/run_test_util.h"

namespace unthrottle::deploy {
namespace {

using testing::CollectFinished;
using testing::ExpectSameParameters;
using testing::Finished;
using testing::ReadFile;
using testing::SmallDriveRun;
using testing::SmallToyRun;
using testing::TempDir;

Finished RunToCompletion(const config::RunConfig& config, const std::filesystem::path& dir) {
  LaunchOptions options;
  options.config = config;
  options.run_dir = dir;
  return CollectFinished(LaunchRun(options), dir);
}

TEST(LockstepDeterminism, SameSeedGivesBitIdenticalCurvesEmbeddedProcessAndRepeated) {
  TempDir dir("lockstep");
  const auto first = RunToCompletion(SmallToyRun(/*seed=*/5, /*steps=*/1500, "embedded"),
                                     dir.path() / "embedded-1");
  const auto second = RunToCompletion(SmallToyRun(/*seed=*/5, /*steps=*/1500, "embedded"),
                                      dir.path() / "embedded-2");
  const auto process =
      RunToCompletion(SmallToyRun(/*seed=*/5, /*steps=*/1500, "process"), dir.path() / "process");
  ASSERT_TRUE(first.outcome.completed);
  ASSERT_TRUE(second.outcome.completed);
  ASSERT_TRUE(process.outcome.completed);
  // 400, 800, 1200 and the final 1500.
  ASSERT_EQ(first.outcome.curve.size(), 4u);
  EXPECT_FALSE(first.curve_csv.empty());
  EXPECT_EQ(first.curve_csv, second.curve_csv);
  EXPECT_EQ(first.curve_csv, process.curve_csv);
  EXPECT_EQ(first.checkpoint.updates(), 1200u);
  ExpectSameParameters(first.checkpoint, second.checkpoint);
  ExpectSameParameters(first.checkpoint, process.checkpoint);
}

TEST(LockstepDeterminism, DifferentSeedsGiveDifferentCurves) {
  TempDir dir("lockstep-seeds");
  const auto a =
      RunToCompletion(SmallToyRun(/*seed=*/1, /*steps=*/800, "embedded"), dir.path() / "a");
  const auto b =
      RunToCompletion(SmallToyRun(/*seed=*/2, /*steps=*/800, "embedded"), dir.path() / "b");
  EXPECT_NE(a.checkpoint.parameters(0).SerializeAsString(),
            b.checkpoint.parameters(0).SerializeAsString());
}

// The learner's thread count changes nothing: a lockstep drive run of a few thousand steps
// gives the same curve.csv and final parameters on one learner thread and on two. Width 96
// is the narrowest round width at which every split of the eigen backend happens on the
// driving observation: ThreadsPay (learner/eigen/sac_step.h) hands the step its pool, so the
// two critics run one per thread and the actor's products split by columns, and the actor's
// Adam step splits by elements (kParallelElements, learner/eigen/worker_pool.h), which at
// width 64 it does not.
TEST(LockstepDeterminism, DriveRunIsBitIdenticalOnOneAndTwoLearnerThreads) {
  TempDir dir("lockstep-threads");
  config::RunConfig config = SmallDriveRun(/*steps=*/3000, /*eval_every=*/1000, /*width=*/96);
  {
    const actors::EnvSpec spec = actors::MakeEnv(config.env())->spec();
    const learner::eigen::SacNetworks networks = learner::eigen::MakeSacNetworks(
        learner::ResolveSacParams(spec.obs_dim, spec.act_dim, config.sac()));
    ASSERT_TRUE(learner::eigen::ThreadsPay(networks, config.sac().batch_size()))
        << "the two-thread run would run on one thread";
    ASSERT_GE(networks.actor_layout.size, learner::eigen::kParallelElements)
        << "the actor's Adam step would not split";
  }
  std::vector<Finished> runs;
  for (int threads : {1, 2}) {
    config.mutable_sac()->set_num_threads(threads);
    const std::filesystem::path run_dir = dir.path() / ("threads-" + std::to_string(threads));
    runs.push_back(RunToCompletion(config, run_dir));
    ASSERT_TRUE(runs.back().outcome.completed);
    EXPECT_NE(ReadFile(run_dir / "run_info.txt")
                  .find("learner_threads: " + std::to_string(threads) + " (sac.num_threads)"),
              std::string::npos);
  }
  // 1000, 2000 and the final 3000; an update per step after learning_starts (400).
  ASSERT_EQ(runs[0].outcome.curve.size(), 3u);
  EXPECT_EQ(runs[0].checkpoint.updates(), 2600u);
  EXPECT_FALSE(runs[0].curve_csv.empty());
  EXPECT_EQ(runs[0].curve_csv, runs[1].curve_csv);
  ExpectSameParameters(runs[0].checkpoint, runs[1].checkpoint);
  // The split Adam steps too: the same moments, bit for bit.
  const ckpt::Checkpoint &one = runs[0].checkpoint, &two = runs[1].checkpoint;
  ASSERT_GT(one.actor_optimizer().slots_size(), 0);
  EXPECT_EQ(one.actor_optimizer().SerializeAsString(), two.actor_optimizer().SerializeAsString());
  EXPECT_EQ(one.critic_optimizer().SerializeAsString(), two.critic_optimizer().SerializeAsString());
  EXPECT_EQ(one.alpha_optimizer().SerializeAsString(), two.alpha_optimizer().SerializeAsString());
}

}  // namespace
}  // namespace unthrottle::deploy
