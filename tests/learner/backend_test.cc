// The learner backend through its interface: determinism, pairing of the arms, entropy modes,
// rejection of bad batches, the policy export. Runs against every backend in kBackends.

#include "learner/backend.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "learner/checkpoint_file.h"
#include "tests/learner/learner_test_util.h"

namespace unthrottle::learner {
namespace {

using testing::OwnedBatch;
using testing::RandomBatch;
using testing::RandomNoise;
using testing::Sac;
using testing::SameCheckpoint;
using testing::SameParameters;

constexpr int kObs = 3;
constexpr int kAct = 2;
constexpr int kBatch = 32;

class BackendTest : public ::testing::TestWithParam<std::string> {
 protected:
  std::unique_ptr<LearnerBackend> Make(config::SacConfig sac, uint64_t seed = 7) {
    sac.set_backend(GetParam());
    return MakeLearnerBackend(kObs, kAct, sac, seed);
  }
};

TEST_P(BackendTest, SameSeedAndBatchesGiveIdenticalParametersAfter100Updates) {
  auto first = Make(Sac({16, 16}, /*bypass_off=*/false));
  auto second = Make(Sac({16, 16}, /*bypass_off=*/false));
  Rng rng(1);
  for (int update = 0; update < 100; ++update) {
    const OwnedBatch batch = RandomBatch(rng, kBatch, kObs, kAct, /*obs_scale=*/3.0);
    first->Update(batch.view());
    second->Update(batch.view());
  }
  std::string difference;
  EXPECT_TRUE(SameCheckpoint(first->SaveCheckpoint(), second->SaveCheckpoint(), &difference))
      << difference;
  EXPECT_EQ(first->updates(), 100u);
}

TEST_P(BackendTest, DifferentSeedsInitialiseDifferently) {
  EXPECT_FALSE(SameParameters(Make(Sac({16}), 1)->SaveCheckpoint(),
                              Make(Sac({16}), 2)->SaveCheckpoint(), ""));
}

TEST_P(BackendTest, ArmsWithOneSeedStartFromIdenticalWeights) {
  config::SacConfig gated = Sac({16, 16}, /*bypass_off=*/false);
  config::SacConfig ungated = gated;
  ungated.set_a_on(0);
  ungated.set_delta(0);
  const ckpt::Checkpoint baseline = Make(Sac({16, 16}))->SaveCheckpoint();
  EXPECT_TRUE(SameCheckpoint(baseline, Make(gated)->SaveCheckpoint()));
  EXPECT_TRUE(SameCheckpoint(baseline, Make(ungated)->SaveCheckpoint()));
}

TEST_P(BackendTest, TargetsStartAsExactCopiesOfTheCritics) {
  const ckpt::Checkpoint checkpoint = Make(Sac({16, 8}))->SaveCheckpoint();
  for (const auto& tensor : checkpoint.parameters()) {
    for (const auto& [online, target] :
         {std::pair{"critic1.", "target1."}, {"critic2.", "target2."}}) {
      if (tensor.name().rfind(online, 0) != 0) continue;
      const msg::Tensor& copy = testing::FindTensor(
          checkpoint, target + tensor.name().substr(std::string(online).size()));
      ASSERT_EQ(copy.data_size(), tensor.data_size());
      for (int i = 0; i < tensor.data_size(); ++i) EXPECT_EQ(copy.data(i), tensor.data(i));
    }
  }
}

TEST_P(BackendTest, InitialisationIsUniformWithinOneOverSqrtFanIn) {
  const ckpt::Checkpoint checkpoint = Make(Sac({16, 8}))->SaveCheckpoint();
  for (const auto& tensor : checkpoint.parameters()) {
    const bool is_weight = tensor.name().size() > 6 &&
                           tensor.name().compare(tensor.name().size() - 6, 6, "weight") == 0;
    if (!is_weight) continue;
    const double bound = 1.0 / std::sqrt(static_cast<double>(tensor.shape(1)));
    float largest = 0;
    for (float value : tensor.data()) largest = std::max(largest, std::abs(value));
    EXPECT_LE(largest, bound) << tensor.name();
    if (tensor.data_size() >= 64) {
      EXPECT_GT(largest, 0.9 * bound) << tensor.name();  // not a narrower initialisation
    }
  }
}

TEST_P(BackendTest, BothArmsUpdateTheCriticIdenticallyInTheirFirstStep) {
  auto baseline = Make(Sac({16, 16}));
  config::SacConfig ungated = Sac({16, 16}, /*bypass_off=*/false);
  ungated.set_a_on(0);
  ungated.set_delta(0);
  auto bypass = Make(ungated);
  const ckpt::Checkpoint initial = baseline->SaveCheckpoint();
  Rng rng(3);
  const OwnedBatch batch = RandomBatch(rng, kBatch, kObs, kAct);
  baseline->Update(batch.view());
  const UpdateDiagnostics report = bypass->Update(batch.view());
  ASSERT_GT(report.dims[0].mask_frac, 0);
  const ckpt::Checkpoint after_baseline = baseline->SaveCheckpoint();
  const ckpt::Checkpoint after_bypass = bypass->SaveCheckpoint();
  for (const char* critic : {"critic1.", "critic2.", "target1.", "target2."}) {
    EXPECT_FALSE(SameParameters(initial, after_bypass, critic)) << critic << " was not updated";
    EXPECT_TRUE(SameParameters(after_baseline, after_bypass, critic)) << critic;
  }
  EXPECT_FALSE(SameParameters(after_baseline, after_bypass, "actor."));
}

TEST_P(BackendTest, GatedArmEqualsBaselineUntilItsMaskFirstFires) {
  auto baseline = Make(Sac({16, 16}));
  auto gated = Make(Sac({16, 16}, /*bypass_off=*/false));  // a_on 0.9, delta 0.001
  Rng rng(5);
  int fired_at = -1;
  for (int update = 0; update < 60 && fired_at < 0; ++update) {
    // Small observations keep |tanh(mu)| far below a_on; then larger ones reach the band.
    const double scale = update < 10 ? 0.1 : 0.5 * (update - 9);
    const OwnedBatch batch = RandomBatch(rng, kBatch, kObs, kAct, scale);
    baseline->Update(batch.view());
    const UpdateDiagnostics report = gated->Update(batch.view());
    bool fired = false;
    for (const auto& dim : report.dims) fired = fired || dim.masked > 0;
    const ckpt::Checkpoint a = baseline->SaveCheckpoint();
    const ckpt::Checkpoint b = gated->SaveCheckpoint();
    // The critic step comes before the bypass term: always equal up to here.
    EXPECT_TRUE(SameParameters(a, b, "critic")) << "update " << update;
    if (fired) {
      fired_at = update;
      EXPECT_FALSE(SameParameters(a, b, "actor.")) << "the firing mask changed nothing";
    } else {
      std::string difference;
      ASSERT_TRUE(SameCheckpoint(a, b, &difference)) << "update " << update << ": " << difference;
    }
  }
  EXPECT_GE(fired_at, 10) << "the mask fired while the policy was far from saturation";
}

TEST_P(BackendTest, EntropyOffUsesAlphaZeroAndNeverChangesLogAlpha) {
  config::SacConfig off = Sac({16});
  off.set_entropy(config::ENTROPY_OFF);
  auto learner = Make(off);
  auto automatic = Make(Sac({16}));
  Rng rng(4);
  for (int update = 0; update < 5; ++update) {
    const OwnedBatch batch = RandomBatch(rng, kBatch, kObs, kAct);
    const UpdateDiagnostics report = learner->Update(batch.view());
    automatic->Update(batch.view());
    EXPECT_EQ(report.alpha, 0.0);
    EXPECT_EQ(report.alpha_loss, 0.0);
  }
  EXPECT_EQ(learner->log_alpha(), 0.0);
  // alpha = exp(0) = 1 in the auto arm's target makes a different critic.
  EXPECT_FALSE(SameParameters(learner->SaveCheckpoint(), automatic->SaveCheckpoint(), "critic1."));
}

TEST_P(BackendTest, FrozenEntropyNeverChangesAlpha) {
  config::SacConfig frozen = Sac({16});
  frozen.set_entropy(config::ENTROPY_FROZEN);
  frozen.set_initial_log_alpha(-1.25);
  auto learner = Make(frozen);
  Rng rng(6);
  for (int update = 0; update < 20; ++update) {
    const OwnedBatch batch = RandomBatch(rng, kBatch, kObs, kAct);
    const UpdateDiagnostics report = learner->Update(batch.view());
    EXPECT_FLOAT_EQ(report.alpha, std::exp(-1.25f));
  }
  EXPECT_EQ(learner->log_alpha(), -1.25);
}

TEST_P(BackendTest, AutoEntropyMovesLogAlpha) {
  auto learner = Make(Sac({16}));
  Rng rng(6);
  const OwnedBatch batch = RandomBatch(rng, kBatch, kObs, kAct);
  const UpdateDiagnostics first = learner->Update(batch.view());
  EXPECT_EQ(first.alpha, 1.0);  // read before its own update
  EXPECT_NE(learner->log_alpha(), 0.0);
  EXPECT_NEAR(std::abs(learner->log_alpha()), 3e-4, 1e-6);  // Adam's first step is lr * sign
  const double log_alpha = learner->log_alpha();
  EXPECT_FLOAT_EQ(learner->Update(batch.view()).alpha, std::exp(log_alpha));
}

TEST_P(BackendTest, RejectsNonFiniteBatchWithoutUpdating) {
  auto learner = Make(Sac({16}, /*bypass_off=*/false));
  Rng rng(8);
  const ckpt::Checkpoint before = learner->SaveCheckpoint();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  struct Case {
    const char* field;
    std::vector<float> OwnedBatch::*column;
    float value;
  };
  const Case cases[] = {{"obs", &OwnedBatch::obs, nan},
                        {"action", &OwnedBatch::action, inf},
                        {"reward", &OwnedBatch::reward, nan},
                        {"next_obs", &OwnedBatch::next_obs, -inf},
                        {"terminated", &OwnedBatch::terminated, nan},
                        {"blame", &OwnedBatch::blame, nan}};
  for (const Case& c : cases) {
    OwnedBatch batch = RandomBatch(rng, kBatch, kObs, kAct);
    (batch.*c.column)[(batch.*c.column).size() - 1] = c.value;
    try {
      learner->Update(batch.view());
      ADD_FAILURE() << "accepted a batch with a bad " << c.field;
    } catch (const BatchError& error) {
      EXPECT_NE(std::string(error.what()).find(std::string("batch.") + c.field + "["),
                std::string::npos)
          << error.what();
    }
    const testing::OwnedNoise noise = RandomNoise(rng, kBatch, kAct);
    EXPECT_THROW(learner->Update(batch.view(), noise.view()), BatchError);
  }
  std::string difference;
  EXPECT_TRUE(SameCheckpoint(before, learner->SaveCheckpoint(), &difference)) << difference;
  EXPECT_EQ(learner->updates(), 0u);
}

TEST_P(BackendTest, ExplicitNoiseLeavesTheGeneratorAlone) {
  auto with_noise = Make(Sac({16}));
  auto without = Make(Sac({16}));
  Rng rng(9);
  const OwnedBatch batch = RandomBatch(rng, kBatch, kObs, kAct);
  const testing::OwnedNoise noise = RandomNoise(rng, kBatch, kAct);
  with_noise->Update(batch.view(), noise.view());
  EXPECT_EQ(with_noise->SaveCheckpoint().rng_state(), without->SaveCheckpoint().rng_state());
  EXPECT_FALSE(SameParameters(with_noise->SaveCheckpoint(), without->SaveCheckpoint(), "actor."));
}

TEST_P(BackendTest, ExportsTheActorUnderTheDocumentedNames) {
  auto learner = Make(Sac({16, 8}));
  const msg::PolicyWeights weights = learner->ExportPolicy(42);
  EXPECT_EQ(weights.version(), 42u);
  EXPECT_EQ(weights.obs_dim(), static_cast<uint32_t>(kObs));
  EXPECT_EQ(weights.act_dim(), static_cast<uint32_t>(kAct));
  const std::vector<std::pair<std::string, std::vector<int64_t>>> expected = {
      {"hidden.0.weight", {16, kObs}}, {"hidden.0.bias", {16}},  {"hidden.1.weight", {8, 16}},
      {"hidden.1.bias", {8}},          {"mu.weight", {kAct, 8}}, {"mu.bias", {kAct}},
      {"log_std.weight", {kAct, 8}},   {"log_std.bias", {kAct}}};
  ASSERT_EQ(weights.tensors_size(), static_cast<int>(expected.size()));
  const ckpt::Checkpoint checkpoint = learner->SaveCheckpoint();
  for (size_t i = 0; i < expected.size(); ++i) {
    const msg::Tensor& tensor = weights.tensors(static_cast<int>(i));
    EXPECT_EQ(tensor.name(), expected[i].first);
    EXPECT_EQ(std::vector<int64_t>(tensor.shape().begin(), tensor.shape().end()),
              expected[i].second);
    const msg::Tensor& stored = testing::FindTensor(checkpoint, "actor." + tensor.name());
    ASSERT_EQ(stored.data_size(), tensor.data_size());
    for (int j = 0; j < tensor.data_size(); ++j) EXPECT_EQ(stored.data(j), tensor.data(j));
  }
}

INSTANTIATE_TEST_SUITE_P(Backends, BackendTest, ::testing::Values("torch", "eigen"),
                         [](const auto& info) { return info.param; });

TEST(BackendFactory, NamesAnUnknownBackend) {
  config::SacConfig sac;
  sac.set_backend("jax");
  try {
    MakeLearnerBackend(kObs, kAct, sac, 1);
    FAIL() << "made a jax backend";
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("jax"), std::string::npos);
  }
}

TEST(BackendFactory, RejectsBypassDimensionOutOfRange) {
  config::SacConfig sac;
  sac.add_bypass_dims(kAct);
  EXPECT_THROW(MakeLearnerBackend(kObs, kAct, sac, 1), std::invalid_argument);
}

}  // namespace
}  // namespace unthrottle::learner
