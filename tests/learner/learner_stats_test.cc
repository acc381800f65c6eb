// The learner role's stats without the wire: when they are due, and what the loop around the
// trainer adds to the trainer's (wall time, wait_frac, the sample batches' receive counters).

#include "learner/learner_stats.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string>

#include "learner/run_backend.h"
#include "proto/unthrottle/stats_keys.h"
#include "tests/learner/learner_test_util.h"

namespace unthrottle::learner {
namespace {

using std::chrono::milliseconds;
using std::chrono::seconds;
using Clock = LearnerStats::Clock;

class LearnerStatsTest : public ::testing::Test {
 protected:
  LearnerStatsTest()
      : config_(testing::SmallTrainingRun(/*obs_dim=*/2, /*act_dim=*/1, /*batch_size=*/8)),
        trainer_(MakeRunBackend(config_), config_.sac().batch_size()),
        core_(config_, /*repeat_requests=*/false),
        // Nothing is written: the folder need not exist.
        checkpoints_(std::filesystem::temp_directory_path() /
                     ("learner-stats-" + std::to_string(::getpid()))) {
    core_.Start(start_);
  }

  double Value(const msg::Stats& stats, const std::string& key) {
    const auto found = stats.values().find(key);
    EXPECT_NE(found, stats.values().end()) << key;
    return found == stats.values().end() ? -1 : found->second;
  }

  const Clock::time_point start_{};
  const config::RunConfig config_;
  Trainer trainer_;
  LearnerCore core_;
  CheckpointWriter checkpoints_;
};

TEST_F(LearnerStatsTest, AreDueOneIntervalAfterTheStartAndAfterEachTake) {
  LearnerStats stats;
  stats.Start(start_);
  EXPECT_FALSE(stats.Due(start_ + LearnerStats::kInterval - milliseconds(1)));
  EXPECT_TRUE(stats.Due(start_ + LearnerStats::kInterval));
  stats.Take(start_ + seconds(3), trainer_, core_, checkpoints_, wire::ReceiveStats{});
  EXPECT_FALSE(stats.Due(start_ + seconds(4) - milliseconds(1)));
  EXPECT_TRUE(stats.Due(start_ + seconds(4)));
}

TEST_F(LearnerStatsTest, AddWallTimeWaitFracAndBatchCountersToTheTrainersStats) {
  LearnerStats stats;
  stats.Start(start_);
  stats.AddWaiting(milliseconds(300));
  stats.AddWaiting(milliseconds(200));
  stats.WeightsPublished(7);
  wire::ReceiveStats batches;
  batches.gaps = 3;
  batches.malformed = 2;
  batches.duplicates = 5;
  const msg::Stats first = stats.Take(start_ + seconds(2), trainer_, core_, checkpoints_, batches);
  EXPECT_EQ(first.role(), "learner");
  EXPECT_DOUBLE_EQ(first.wall_time_s(), 2.0);
  EXPECT_DOUBLE_EQ(Value(first, stats::kWaitFrac), 0.25) << "0.5 s waited of 2 s";
  EXPECT_DOUBLE_EQ(Value(first, stats::kBatchGaps), 3);
  EXPECT_DOUBLE_EQ(Value(first, stats::kBatchMalformed), 2);
  EXPECT_DOUBLE_EQ(Value(first, stats::kWeightsVersion), 7) << "the trainer's, fed the newest";
  EXPECT_DOUBLE_EQ(Value(first, stats::kTotalUpdates), 90) << "the core's counters";

  // The next interval counts its own waiting; the wall time keeps counting from the start.
  stats.AddWaiting(milliseconds(100));
  const msg::Stats second = stats.Take(start_ + seconds(6), trainer_, core_, checkpoints_, batches);
  EXPECT_DOUBLE_EQ(second.wall_time_s(), 6.0);
  EXPECT_DOUBLE_EQ(Value(second, stats::kWaitFrac), 0.025) << "0.1 s waited of 4 s";
}

TEST_F(LearnerStatsTest, AnEmptyIntervalHasNoWaitFrac) {
  LearnerStats stats;
  stats.Start(start_);
  stats.AddWaiting(milliseconds(5));
  const msg::Stats at_start = stats.Take(start_, trainer_, core_, checkpoints_, {});
  EXPECT_DOUBLE_EQ(Value(at_start, stats::kWaitFrac), 0);
  EXPECT_DOUBLE_EQ(at_start.wall_time_s(), 0);
}

}  // namespace
}  // namespace unthrottle::learner
