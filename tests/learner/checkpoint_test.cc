// Checkpoints: files written atomically, read back with clear errors, and a loaded learner
// continuing exactly as the saved one would have.

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "learner/backend.h"
#include "learner/checkpoint_file.h"
#include "tests/learner/learner_test_util.h"

namespace unthrottle::learner {
namespace {

using testing::OwnedBatch;
using testing::RandomBatch;
using testing::Sac;
using testing::SameCheckpoint;

constexpr int kObs = 3;
constexpr int kAct = 2;
constexpr int kBatch = 32;

std::filesystem::path TempDir(const std::string& name) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() /
      ("unthrottle-learner-" + name + "-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

class CheckpointTest : public ::testing::TestWithParam<std::string> {
 protected:
  std::unique_ptr<LearnerBackend> Make(config::SacConfig sac, uint64_t seed = 11) {
    sac.set_backend(GetParam());
    return MakeLearnerBackend(kObs, kAct, sac, seed);
  }
};

TEST_P(CheckpointTest, LoadingAndContinuingIsBitIdenticalToNeverStopping) {
  config::SacConfig sac = Sac({16, 16}, /*bypass_off=*/false);
  sac.set_a_on(0);
  sac.set_delta(0);
  auto original = Make(sac);
  Rng rng(12);
  std::vector<OwnedBatch> batches;
  for (int i = 0; i < 10; ++i) batches.push_back(RandomBatch(rng, kBatch, kObs, kAct));
  for (int i = 0; i < 5; ++i) original->Update(batches[i].view());

  const std::filesystem::path path = TempDir("continue") / "learner-5.ckpt";
  WriteCheckpointFile(original->SaveCheckpoint(), path);
  auto resumed = Make(sac, /*seed=*/999);  // everything must come from the file
  resumed->LoadCheckpoint(ReadCheckpointFile(path));
  EXPECT_EQ(resumed->updates(), 5u);
  std::string difference;
  ASSERT_TRUE(SameCheckpoint(original->SaveCheckpoint(), resumed->SaveCheckpoint(), &difference))
      << difference;

  for (int i = 5; i < 10; ++i) {
    const UpdateDiagnostics a = original->Update(batches[i].view());
    const UpdateDiagnostics b = resumed->Update(batches[i].view());
    EXPECT_EQ(a.critic_loss, b.critic_loss);
    EXPECT_EQ(a.actor_loss, b.actor_loss);
    EXPECT_EQ(a.alpha, b.alpha);
  }
  EXPECT_TRUE(SameCheckpoint(original->SaveCheckpoint(), resumed->SaveCheckpoint(), &difference))
      << difference;
  std::filesystem::remove_all(path.parent_path());
}

TEST_P(CheckpointTest, CheckpointHoldsEveryNetworkAndOptimiser) {
  auto learner = Make(Sac({16}));
  Rng rng(13);
  learner->Update(RandomBatch(rng, kBatch, kObs, kAct).view());
  const ckpt::Checkpoint checkpoint = learner->SaveCheckpoint();
  for (const char* prefix : {"actor.", "critic1.", "critic2.", "target1.", "target2."}) {
    int count = 0;
    for (const auto& tensor : checkpoint.parameters()) count += tensor.name().rfind(prefix, 0) == 0;
    EXPECT_EQ(count, std::string(prefix) == "actor." ? 6 : 4) << prefix;
  }
  EXPECT_EQ(checkpoint.actor_optimizer().slots_size(), 6);
  EXPECT_EQ(checkpoint.critic_optimizer().slots_size(), 8);
  ASSERT_EQ(checkpoint.alpha_optimizer().slots_size(), 1);
  EXPECT_EQ(checkpoint.alpha_optimizer().slots(0).step(), 1);
  EXPECT_EQ(checkpoint.updates(), 1u);
  EXPECT_FALSE(checkpoint.rng_state().empty());
  EXPECT_EQ(checkpoint.backend(), GetParam());
}

TEST_P(CheckpointTest, WarmStartIntoFrozenEntropyHoldsTheLoadedAlpha) {
  auto trained = Make(Sac({16}));
  Rng rng(14);
  for (int i = 0; i < 3; ++i) trained->Update(RandomBatch(rng, kBatch, kObs, kAct).view());
  const double loaded = trained->log_alpha();
  ASSERT_NE(loaded, 0.0);

  config::SacConfig frozen = Sac({16});
  frozen.set_entropy(config::ENTROPY_FROZEN);
  auto learner = Make(frozen);
  learner->LoadCheckpoint(trained->SaveCheckpoint());
  for (int i = 0; i < 3; ++i) {
    const UpdateDiagnostics report = learner->Update(RandomBatch(rng, kBatch, kObs, kAct).view());
    EXPECT_FLOAT_EQ(report.alpha, std::exp(loaded));
  }
  EXPECT_EQ(learner->log_alpha(), loaded);
}

TEST_P(CheckpointTest, RejectsMismatchedShapesAndChangesNothing) {
  auto source = Make(Sac({16}));
  auto learner = Make(Sac({16, 16}));
  const ckpt::Checkpoint before = learner->SaveCheckpoint();
  try {
    learner->LoadCheckpoint(source->SaveCheckpoint());
    FAIL() << "loaded a checkpoint with other hidden sizes";
  } catch (const CheckpointError& error) {
    EXPECT_NE(std::string(error.what()).find("hidden"), std::string::npos) << error.what();
  }

  ckpt::Checkpoint misshapen = before;
  for (auto& tensor : *misshapen.mutable_parameters()) {
    if (tensor.name() != "critic2.out.weight") continue;
    tensor.set_shape(1, tensor.shape(1) - 1);
    tensor.mutable_data()->RemoveLast();
  }
  // Make every other tensor differ, so a partial load would show.
  for (auto& tensor : *misshapen.mutable_parameters())
    if (tensor.name() != "critic2.out.weight")
      for (auto& value : *tensor.mutable_data()) value += 1;
  try {
    learner->LoadCheckpoint(misshapen);
    FAIL() << "loaded a misshapen tensor";
  } catch (const CheckpointError& error) {
    EXPECT_NE(std::string(error.what()).find("critic2.out.weight"), std::string::npos)
        << error.what();
  }

  ckpt::Checkpoint incomplete = before;
  incomplete.mutable_parameters()->RemoveLast();
  EXPECT_THROW(learner->LoadCheckpoint(incomplete), CheckpointError);
  ckpt::Checkpoint bad_rng = before;
  bad_rng.set_rng_state("short");
  EXPECT_THROW(learner->LoadCheckpoint(bad_rng), CheckpointError);
  std::string difference;
  EXPECT_TRUE(SameCheckpoint(before, learner->SaveCheckpoint(), &difference)) << difference;
}

INSTANTIATE_TEST_SUITE_P(Backends, CheckpointTest, ::testing::Values("torch", "eigen"),
                         [](const auto& info) { return info.param; });

TEST(CheckpointFile, NamesAMissingFile) {
  try {
    ReadCheckpointFile("/nonexistent/learner.ckpt");
    FAIL();
  } catch (const CheckpointError& error) {
    EXPECT_NE(std::string(error.what()).find("/nonexistent/learner.ckpt"), std::string::npos);
  }
}

TEST(CheckpointFile, RejectsACorruptFile) {
  const std::filesystem::path dir = TempDir("corrupt");
  for (const std::string& content : {std::string(), std::string("\xff\xff\xff garbage", 12)}) {
    std::ofstream(dir / "bad.ckpt", std::ios::binary) << content;
    EXPECT_THROW(ReadCheckpointFile(dir / "bad.ckpt"), CheckpointError) << content.size();
  }
  std::filesystem::remove_all(dir);
}

TEST(CheckpointFile, ReplacesAnOldFileWholeAndLeavesNoTemporaryFile) {
  const std::filesystem::path dir = TempDir("atomic");
  const std::filesystem::path path = dir / "sub" / "learner.ckpt";
  ckpt::Checkpoint first;
  first.set_format_version(1);
  first.set_updates(1);
  WriteCheckpointFile(first, path);
  ckpt::Checkpoint second = first;
  second.set_updates(2);
  WriteCheckpointFile(second, path);
  EXPECT_EQ(ReadCheckpointFile(path).updates(), 2u);
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(path.parent_path())) {
    ++files;
    EXPECT_EQ(entry.path().filename(), "learner.ckpt");
  }
  EXPECT_EQ(files, 1);
  std::filesystem::remove_all(dir);
}

TEST(CheckpointFile, FailsToWriteIntoAFileAsFolderAndKeepsNothingHalfWritten) {
  const std::filesystem::path dir = TempDir("unwritable");
  std::ofstream(dir / "blocker") << "x";
  ckpt::Checkpoint checkpoint;
  checkpoint.set_format_version(1);
  EXPECT_THROW(WriteCheckpointFile(checkpoint, dir / "blocker" / "learner.ckpt"), CheckpointError);
  std::filesystem::remove_all(dir);
}

// What a learner checkpoints: a run (T = 40, ls = 10, ups = 1: U = 30), its backend, its core.
class CheckpointWriterTest : public ::testing::Test {
 protected:
  static config::RunConfig Config() {
    config::RunConfig config;
    config.set_run_id("writer-run");
    config.set_total_steps(40);
    config.mutable_replay()->set_learning_starts(10);
    config.mutable_eval()->set_eval_every(10);
    config.mutable_sac()->set_batch_size(kBatch);
    config.mutable_sac()->set_prefetch(2);
    config.mutable_sac()->set_backend("eigen");
    config.mutable_sac()->add_hidden(8);
    return config;
  }

  const config::RunConfig config = Config();
  const std::unique_ptr<LearnerBackend> backend =
      MakeLearnerBackend(kObs, kAct, config.sac(), /*seed=*/5);
  LearnerCore core{config, /*repeat_requests=*/false};
};

TEST_F(CheckpointWriterTest, WritesTheBackendTheCoresPositionSnapshotsAndConfigOncePerIndex) {
  const std::filesystem::path dir = TempDir("writer");
  msg::EvalSnapshot owed;
  owed.set_env_step(20);
  core.Restore(/*done=*/12, /*env_steps=*/22, {owed});

  CheckpointWriter writer(dir);
  EXPECT_TRUE(writer.Write(*backend, core, config));
  EXPECT_FALSE(writer.Write(*backend, core, config)) << "index 12 is written already";
  EXPECT_TRUE(writer.Write(*backend, core, config, /*force=*/true));
  EXPECT_EQ(writer.written(), 2u);
  const ckpt::Checkpoint read = ReadCheckpointFile(CheckpointPath(dir, 12));
  EXPECT_EQ(read.request_index(), 12u);
  EXPECT_EQ(read.env_steps(), 22u);
  ASSERT_EQ(read.unacknowledged_snapshots_size(), 1);
  EXPECT_EQ(read.unacknowledged_snapshots(0).env_step(), 20u);
  EXPECT_EQ(read.config().run_id(), "writer-run");
  std::string difference;
  EXPECT_TRUE(SameCheckpoint(read, AssembleCheckpoint(*backend, core, config), &difference))
      << difference;

  // A restored learner's own checkpoint is not written again.
  EXPECT_FALSE(CheckpointWriter(dir, /*written_at=*/12).Write(*backend, core, config));
  std::filesystem::remove_all(dir);
}

TEST_F(CheckpointWriterTest, CountsAFailedWriteAndWritesTheIndexOnTheNextTry) {
  const std::filesystem::path dir = TempDir("writer-fails");
  std::ofstream(dir / "checkpoints") << "a file where the folder goes";
  CheckpointWriter writer(dir);
  EXPECT_FALSE(writer.Write(*backend, core, config));
  EXPECT_EQ(writer.failures(), 1u);
  std::filesystem::remove(dir / "checkpoints");
  EXPECT_TRUE(writer.Write(*backend, core, config)) << "the failed index is still to write";
  EXPECT_EQ(writer.written(), 1u);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace unthrottle::learner
