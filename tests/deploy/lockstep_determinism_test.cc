// Lockstep (one actor, ratio 1, lead 1, lag 0) computes what a single loop computes: the same
// seed and config give bit-identical curves in embedded mode, in process mode, and across
// repetitions; and the learner ends with bit-identical parameters.

#include <gtest/gtest.h>
#include <unistd.h>

#include "deploy/launcher.h"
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
  const auto process = RunToCompletion(SmallToyRun(/*seed=*/5, /*steps=*/1500, "process"),
                                       dir.path() / "process");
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
  const auto a = RunToCompletion(SmallToyRun(/*seed=*/1, /*steps=*/800, "embedded"), dir.path() / "a");
  const auto b = RunToCompletion(SmallToyRun(/*seed=*/2, /*steps=*/800, "embedded"), dir.path() / "b");
  EXPECT_NE(a.checkpoint.parameters(0).SerializeAsString(),
            b.checkpoint.parameters(0).SerializeAsString());
}

// The learner's thread count changes nothing: a lockstep drive run whose networks are large
// enough for the eigen backend to use its threads (learner/eigen/sac_step.h, ThreadsPay) gives
// the same curve and final parameters on one learner thread and on two.
TEST(LockstepDeterminism, DriveRunIsBitIdenticalOnOneAndTwoLearnerThreads) {
  TempDir dir("lockstep-threads");
  config::RunConfig config = SmallDriveRun(/*steps=*/1200, /*eval_every=*/600, /*width=*/128);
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
  ASSERT_EQ(runs[0].outcome.curve.size(), 2u);
  EXPECT_EQ(runs[0].checkpoint.updates(), 800u);
  EXPECT_EQ(runs[0].curve_csv, runs[1].curve_csv);
  ExpectSameParameters(runs[0].checkpoint, runs[1].checkpoint);
}

}  // namespace
}  // namespace unthrottle::deploy
