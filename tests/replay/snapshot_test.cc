#include "replay/snapshot.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "tests/replay/test_data.h"

namespace unthrottle::replay {
namespace {

namespace fs = std::filesystem;
using test_data::ExpectSameTable;
using test_data::MakeBatch;
using test_data::MakeConfig;
using ::testing::HasSubstr;

class SnapshotTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("replay_snapshot_test_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // A core with `steps` single-actor steps in batches of 3, some requests served and two
  // pending.
  static ReplayCore Filled(const config::RunConfig& config, uint64_t steps) {
    ReplayCore core(config);
    for (uint64_t step = 1; step <= steps; step += 3) {
      const uint32_t count = static_cast<uint32_t>(std::min<uint64_t>(3, steps - step + 1));
      EXPECT_EQ(core.Admit(MakeBatch(/*actor=*/0, step, count)).admission, Admission::kInserted);
    }
    msg::SampleRequest request;
    request.set_batch_size(5);
    for (uint64_t k = 1; k <= 3; ++k) {
      request.set_request_index(k);
      EXPECT_EQ(core.AddRequest(request), std::nullopt);
    }
    msg::SampleBatch batch;
    EXPECT_TRUE(core.ServeNext(&batch));
    msg::TransitionBatch bad = MakeBatch(/*actor=*/0, steps + 1, 1);
    bad.set_blame(0, 3.0f);
    EXPECT_EQ(core.Admit(bad).admission, Admission::kRejected);
    return core;
  }

  static void ExpectSameCore(const ReplayCore& expected, ReplayCore& actual) {
    ExpectSameTable(expected.table(), actual.table());
    const ReplayCore::State a = expected.state();
    const ReplayCore::State b = actual.state();
    EXPECT_EQ(a.limiter.inserted_total, b.limiter.inserted_total);
    EXPECT_EQ(a.limiter.served, b.limiter.served);
    EXPECT_EQ(a.limiter.actor_inserted, b.limiter.actor_inserted);
    EXPECT_EQ(a.limiter.actor_credit, b.limiter.actor_credit);
    EXPECT_EQ(a.limiter.learner_waits, b.limiter.learner_waits);
    EXPECT_EQ(a.limiter.actor_waits, b.limiter.actor_waits);
    EXPECT_EQ(a.counters.accepted_batches, b.counters.accepted_batches);
    EXPECT_EQ(a.counters.rejected_batches, b.counters.rejected_batches);
    EXPECT_EQ(a.counters.duplicate_batches, b.counters.duplicate_batches);
    EXPECT_EQ(a.pending_requests, b.pending_requests);
    EXPECT_EQ(a.last_served_index, b.last_served_index);
  }

  static void Corrupt(const fs::path& file) {
    std::fstream stream(file, std::ios::in | std::ios::out | std::ios::binary);
    ASSERT_TRUE(stream) << file;
    stream.seekg(0, std::ios::end);
    const std::streamoff size = stream.tellg();
    ASSERT_GT(size, 16);
    stream.seekp(size / 2);
    const char garbage[4] = {'\x5a', '\x5a', '\x5a', '\x5a'};
    stream.write(garbage, sizeof(garbage));
  }

  fs::path dir_;
};

TEST_F(SnapshotTest, RoundTripRestoresTheTableAndItsBookkeeping) {
  const config::RunConfig config = MakeConfig(/*capacity=*/64, /*learning_starts=*/4,
                                              /*updates_per_step=*/1.0, /*max_step_lead=*/100);
  ReplayCore original = Filled(config, /*steps=*/20);
  const fs::path folder = WriteSnapshot(original, dir_);
  EXPECT_EQ(folder.filename(), "snapshot-00000001");
  ReplayCore restored = LoadSnapshot(folder, config);
  ExpectSameCore(original, restored);
  // Both serve the pending requests identically: same rows, same sampler position.
  msg::SampleBatch expected;
  msg::SampleBatch actual;
  ASSERT_TRUE(original.ServeNext(&expected));
  ASSERT_TRUE(restored.ServeNext(&actual));
  EXPECT_EQ(expected.SerializeAsString(), actual.SerializeAsString());
}

TEST_F(SnapshotTest, RoundTripAfterTheRingWrapped) {
  const config::RunConfig config = MakeConfig(/*capacity=*/7, /*learning_starts=*/0,
                                              /*updates_per_step=*/1.0, /*max_step_lead=*/100);
  ReplayCore original = Filled(config, /*steps=*/23);
  ASSERT_EQ(original.table().size(), 7u);
  ASSERT_NE(original.table().cursor().next, 0u);
  ReplayCore restored = LoadSnapshot(WriteSnapshot(original, dir_), config);
  ExpectSameCore(original, restored);
}

TEST_F(SnapshotTest, RoundTripOfAnEmptyTable) {
  const config::RunConfig config = MakeConfig(/*capacity=*/7);
  ReplayCore original(config);
  ReplayCore restored = LoadSnapshot(WriteSnapshot(original, dir_), config);
  ExpectSameCore(original, restored);
}

TEST_F(SnapshotTest, SnapshotWithoutMarkerIsIgnoredByRestore) {
  const config::RunConfig config = MakeConfig(/*capacity=*/64, /*learning_starts=*/0,
                                              /*updates_per_step=*/1.0, /*max_step_lead=*/100);
  const ReplayCore older = Filled(config, /*steps=*/6);
  const fs::path older_folder = WriteSnapshot(older, dir_);
  const fs::path newer_folder = WriteSnapshot(Filled(config, /*steps=*/12), dir_);
  fs::remove(newer_folder / "COMPLETE");

  EXPECT_EQ(CompleteSnapshots(dir_), std::vector<fs::path>{older_folder});
  EXPECT_THROW(LoadSnapshot(newer_folder, config), SnapshotError);
  std::optional<RestoredReplay> restored = RestoreNewest(dir_, config);
  ASSERT_TRUE(restored.has_value());
  EXPECT_EQ(restored->snapshot, older_folder);
  ExpectSameCore(older, restored->core);
}

TEST_F(SnapshotTest, RestoreFindsNothingWhereNoSnapshotIsComplete) {
  const config::RunConfig config = MakeConfig(/*capacity=*/16);
  EXPECT_FALSE(RestoreNewest(dir_, config).has_value());
  fs::remove(WriteSnapshot(Filled(config, /*steps=*/4), dir_) / "COMPLETE");
  EXPECT_FALSE(RestoreNewest(dir_, config).has_value());
}

TEST_F(SnapshotTest, CorruptDataFileGivesAClearErrorAndThePreviousSnapshotIsUsed) {
  const config::RunConfig config = MakeConfig(/*capacity=*/256, /*learning_starts=*/0,
                                              /*updates_per_step=*/1.0, /*max_step_lead=*/1000);
  const ReplayCore older = Filled(config, /*steps=*/90);
  const fs::path older_folder = WriteSnapshot(older, dir_);
  const fs::path newer_folder = WriteSnapshot(Filled(config, /*steps=*/200), dir_);
  Corrupt(newer_folder / "obs.zst");

  try {
    LoadSnapshot(newer_folder, config);
    FAIL() << "a corrupt column loaded";
  } catch (const SnapshotError& error) {
    EXPECT_THAT(error.what(), HasSubstr((newer_folder / "obs.zst").string()));
    EXPECT_THAT(error.what(), HasSubstr("corrupt"));
  }
  std::optional<RestoredReplay> restored = RestoreNewest(dir_, config);
  ASSERT_TRUE(restored.has_value());
  EXPECT_EQ(restored->snapshot, older_folder);
  ExpectSameCore(older, restored->core);
}

TEST_F(SnapshotTest, TruncatedMissingOrCorruptFilesAreReportedByName) {
  const config::RunConfig config = MakeConfig(/*capacity=*/64);
  const ReplayCore core = Filled(config, /*steps=*/30);
  const fs::path truncated = WriteSnapshot(core, dir_ / "truncated");
  fs::resize_file(truncated / "next_obs.zst", fs::file_size(truncated / "next_obs.zst") / 2);
  const fs::path missing = WriteSnapshot(core, dir_ / "missing");
  fs::remove(missing / "blame.zst");
  const fs::path header = WriteSnapshot(core, dir_ / "header");
  Corrupt(header / "header.zst");
  for (const fs::path& broken :
       {truncated / "next_obs.zst", missing / "blame.zst", header / "header.zst"}) {
    try {
      LoadSnapshot(broken.parent_path(), config);
      ADD_FAILURE() << "loaded despite " << broken;
    } catch (const SnapshotError& error) {
      EXPECT_THAT(error.what(), HasSubstr(broken.string()));
    }
  }
}

TEST_F(SnapshotTest, RestoreFailsLoudlyWhenNoCompleteSnapshotLoads) {
  const config::RunConfig config = MakeConfig(/*capacity=*/64);
  Corrupt(WriteSnapshot(Filled(config, /*steps=*/30), dir_) / "reward.zst");
  try {
    RestoreNewest(dir_, config);
    FAIL() << "restored from a corrupt snapshot";
  } catch (const SnapshotError& error) {
    EXPECT_THAT(error.what(), HasSubstr("none of the 1 complete snapshots"));
    EXPECT_THAT(error.what(), HasSubstr("reward.zst"));
  }
}

TEST_F(SnapshotTest, RefusesASnapshotOfAnotherTableShape) {
  const config::RunConfig config = MakeConfig(/*capacity=*/64);
  const fs::path folder = WriteSnapshot(Filled(config, /*steps=*/9), dir_);
  config::RunConfig other = config;
  other.mutable_env()->set_obs_dim(5);
  try {
    LoadSnapshot(folder, other);
    FAIL() << "loaded into another observation space";
  } catch (const SnapshotError& error) {
    EXPECT_THAT(error.what(), HasSubstr("obs_dim 3, this run has 5"));
  }
  other = config;
  other.mutable_replay()->set_capacity(65);
  EXPECT_THROW(LoadSnapshot(folder, other), SnapshotError);
}

TEST_F(SnapshotTest, KeepsTheNewestTwoCompleteSnapshotsAndDropsLeftovers) {
  const config::RunConfig config = MakeConfig(/*capacity=*/16);
  const ReplayCore core = Filled(config, /*steps=*/4);
  fs::remove(WriteSnapshot(core, dir_) / "COMPLETE");  // 1: a leftover cut short
  WriteSnapshot(core, dir_);                           // 2
  const fs::path third = WriteSnapshot(core, dir_);
  const fs::path fourth = WriteSnapshot(core, dir_);
  EXPECT_EQ(CompleteSnapshots(dir_), (std::vector<fs::path>{fourth, third}));
  int folders = 0;
  for ([[maybe_unused]] const auto& entry : fs::directory_iterator(dir_)) ++folders;
  EXPECT_EQ(folders, 2);
  EXPECT_EQ(fourth.filename(), "snapshot-00000004");
}

}  // namespace
}  // namespace unthrottle::replay
