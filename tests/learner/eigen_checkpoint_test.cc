// Checkpoints and policy exports across the two backends: each loads the other's checkpoint
// exactly (everything but the generator, which only its own backend restores), training
// continues across a switch in either direction, and both export the same policy message.

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string>

#include "learner/backend.h"
#include "learner/checkpoint_file.h"
#include "tests/learner/eigen_test_util.h"
#include "tests/learner/learner_test_util.h"

namespace unthrottle::learner {
namespace {

using testing::OwnedBatch;
using testing::OwnedNoise;
using testing::SameCheckpoint;

constexpr int kObs = 5;
constexpr int kAct = 2;
constexpr int kBatch = 64;
const std::vector<int> kHidden = {32, 16};

std::unique_ptr<LearnerBackend> Make(const std::string& backend, uint64_t seed,
                                     bool bypass_off = false) {
  config::SacConfig sac = testing::Sac(kHidden, bypass_off);
  sac.set_backend(backend);
  sac.set_a_on(0);
  sac.set_delta(0);
  return MakeLearnerBackend(kObs, kAct, sac, seed);
}

void Train(LearnerBackend& learner, int updates, Rng& rng) {
  for (int i = 0; i < updates; ++i)
    learner.Update(testing::RandomBatch(rng, kBatch, kObs, kAct, /*obs_scale=*/2.0).view());
}

// The checkpoint without what belongs to the backend that wrote it.
ckpt::Checkpoint Common(ckpt::Checkpoint checkpoint) {
  checkpoint.clear_backend();
  checkpoint.clear_rng_state();
  return checkpoint;
}

class CrossBackendTest : public ::testing::TestWithParam<std::pair<std::string, std::string>> {};

TEST_P(CrossBackendTest, LoadsTheOtherBackendsCheckpointExactly) {
  const auto& [writer_name, reader_name] = GetParam();
  auto writer = Make(writer_name, 1);
  Rng rng(2);
  Train(*writer, 3, rng);
  auto reader = Make(reader_name, 3);
  const std::string generator = reader->SaveCheckpoint().rng_state();
  const ckpt::Checkpoint written = writer->SaveCheckpoint();
  reader->LoadCheckpoint(written);

  const ckpt::Checkpoint read = reader->SaveCheckpoint();
  std::string difference;
  EXPECT_TRUE(SameCheckpoint(Common(written), Common(read), &difference)) << difference;
  EXPECT_EQ(read.backend(), reader_name);
  EXPECT_EQ(read.rng_state(), generator) << "restored another backend's generator";
  EXPECT_EQ(reader->updates(), 3u);
  EXPECT_EQ(reader->log_alpha(), writer->log_alpha());
}

TEST_P(CrossBackendTest, TrainingContinuesAcrossTheSwitch) {
  const auto& [writer_name, reader_name] = GetParam();
  auto writer = Make(writer_name, 4);
  Rng rng(5);
  Train(*writer, 3, rng);
  auto reader = Make(reader_name, 6);
  reader->LoadCheckpoint(writer->SaveCheckpoint());
  for (int update = 0; update < 3; ++update) {
    const OwnedBatch batch = testing::RandomBatch(rng, kBatch, kObs, kAct, /*obs_scale=*/2.0);
    const OwnedNoise noise = testing::RandomNoise(rng, kBatch, kAct);
    const UpdateDiagnostics expected = writer->Update(batch.view(), noise.view());
    const UpdateDiagnostics actual = reader->Update(batch.view(), noise.view());
    EXPECT_LE(testing::RelativeError(expected.critic_loss, actual.critic_loss), 1e-5);
    EXPECT_LE(testing::RelativeError(expected.actor_loss, actual.actor_loss), 1e-5);
    EXPECT_LE(testing::RelativeError(expected.bypass_grad_ratio, actual.bypass_grad_ratio), 1e-4);
    EXPECT_EQ(expected.dims[1].masked, actual.dims[1].masked);
  }
  const testing::TensorError largest = testing::LargestError(
      testing::StateErrors(writer->SaveCheckpoint(), reader->SaveCheckpoint()));
  EXPECT_LE(largest.relative, 1e-5) << largest.name;
  EXPECT_EQ(reader->updates(), 6u);
}

TEST_P(CrossBackendTest, ExportsTheSamePolicyFromTheSameCheckpoint) {
  const auto& [writer_name, reader_name] = GetParam();
  auto writer = Make(writer_name, 7);
  Rng rng(8);
  Train(*writer, 2, rng);
  auto reader = Make(reader_name, 9);
  reader->LoadCheckpoint(writer->SaveCheckpoint());
  std::string difference;
  google::protobuf::util::MessageDifferencer differencer;
  differencer.ReportDifferencesToString(&difference);
  EXPECT_TRUE(differencer.Compare(writer->ExportPolicy(5), reader->ExportPolicy(5))) << difference;
}

INSTANTIATE_TEST_SUITE_P(Directions, CrossBackendTest,
                         ::testing::Values(std::pair<std::string, std::string>{"torch", "eigen"},
                                           std::pair<std::string, std::string>{"eigen", "torch"}),
                         [](const auto& info) {
                           return info.param.first + "To" + info.param.second;
                         });

TEST(EigenCheckpointTest, ThroughAFileContinuesBitIdenticallyWithItsGenerator) {
  auto original = Make("eigen", 10);
  Rng rng(11);
  Train(*original, 4, rng);
  const auto path = std::filesystem::temp_directory_path() /
                    ("unthrottle-eigen-ckpt-" + std::to_string(::getpid())) / "learner.ckpt";
  WriteCheckpointFile(original->SaveCheckpoint(), path);
  auto resumed = Make("eigen", 12);
  resumed->LoadCheckpoint(ReadCheckpointFile(path));
  std::filesystem::remove_all(path.parent_path());
  Rng copy = rng;
  Train(*original, 3, rng);
  Train(*resumed, 3, copy);
  std::string difference;
  EXPECT_TRUE(SameCheckpoint(original->SaveCheckpoint(), resumed->SaveCheckpoint(), &difference))
      << difference;
}

TEST(EigenCheckpointTest, RejectsAGeneratorStateOfAnotherSizeAndChangesNothing) {
  auto learner = Make("eigen", 13);
  const ckpt::Checkpoint before = learner->SaveCheckpoint();
  ckpt::Checkpoint bad = before;
  bad.set_rng_state(before.rng_state() + "x");
  for (auto& value : *bad.mutable_parameters(0)->mutable_data()) value += 1;
  try {
    learner->LoadCheckpoint(bad);
    FAIL() << "loaded a generator state of " << bad.rng_state().size() << " bytes";
  } catch (const CheckpointError& error) {
    EXPECT_NE(std::string(error.what()).find("rng_state"), std::string::npos) << error.what();
  }
  std::string difference;
  EXPECT_TRUE(SameCheckpoint(before, learner->SaveCheckpoint(), &difference)) << difference;
}

}  // namespace
}  // namespace unthrottle::learner
