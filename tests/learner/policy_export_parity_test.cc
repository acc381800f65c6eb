// The exported weights run in the actors' Eigen policy give what the learner's LibTorch actor
// computes: mu, log_std, the sampled action (same noise) and the mean action, to 1e-5.

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <vector>

#include "actors/policy/eigen_policy.h"
#include "learner/backend.h"
#include "learner/torch/networks.h"
#include "tests/learner/learner_test_util.h"

namespace unthrottle::learner {
namespace {

constexpr double kTolerance = 1e-5;

struct Shape {
  const char* name;
  int obs_dim, act_dim;
  std::vector<int> hidden;
};

void PrintTo(const Shape& shape, std::ostream* out) { *out << shape.name; }

class PolicyExportParityTest : public ::testing::TestWithParam<Shape> {};

// The learner's actor, rebuilt from its checkpoint.
Actor ActorFromCheckpoint(const ckpt::Checkpoint& checkpoint, const Shape& shape) {
  Actor actor(shape.obs_dim, shape.act_dim, shape.hidden);
  torch::NoGradGuard no_grad;
  for (auto& item : actor->named_parameters()) {
    const msg::Tensor& stored = testing::FindTensor(checkpoint, "actor." + item.key());
    item.value().copy_(torch::from_blob(const_cast<float*>(stored.data().data()),
                                        item.value().sizes(), torch::kFloat));
  }
  return actor;
}

// How large the terms are that a head's output sums (|W| |latent| + |b| per element): single
// precision rounds relative to them, not to the result, which may be small after cancelling.
struct HeadMagnitudes {
  torch::Tensor mu, log_std;
};
HeadMagnitudes Magnitudes(Actor& actor, const torch::Tensor& obs) {
  torch::Tensor latent = obs;
  for (auto layer : actor->hidden_layers()) latent = torch::relu(layer->forward(latent));
  const auto parameters = actor->named_parameters();
  auto magnitude = [&](const std::string& head) {
    return latent.abs().mm(parameters[head + ".weight"].abs().t()) +
           parameters[head + ".bias"].abs();
  };
  return {magnitude("mu"), magnitude("log_std")};
}

// The largest |expected - actual| / max(1, scale): 1e-5 absolute for values of order one,
// relative to the magnitude of the summed terms where large inputs make them large.
double LargestDifference(const torch::Tensor& expected, const std::vector<float>& actual,
                         const torch::Tensor& scale) {
  const torch::Tensor got =
      torch::from_blob(const_cast<float*>(actual.data()), expected.sizes(), torch::kFloat);
  return ((expected - got).abs() / scale.clamp_min(1)).max().item<double>();
}

TEST_P(PolicyExportParityTest, EigenPolicyAgreesWithTheTorchActor) {
  const Shape& shape = GetParam();
  auto learner = MakeLearnerBackend(shape.obs_dim, shape.act_dim, testing::Sac(shape.hidden),
                                    /*run_seed=*/31);
  Rng rng(32);
  for (int update = 0; update < 3; ++update)
    learner->Update(testing::RandomBatch(rng, 64, shape.obs_dim, shape.act_dim).view());
  const msg::PolicyWeights weights = learner->ExportPolicy(3);
  Actor actor = ActorFromCheckpoint(learner->SaveCheckpoint(), shape);
  actors::EigenPolicy policy(weights);
  ASSERT_EQ(policy.version(), 3u);

  // Ordinary inputs, and large ones that drive log_std into its clamp and tanh to +-1.
  for (double scale : {1.0, 300.0}) {
    const int n = 40;
    std::vector<float> obs, noise;
    for (int i = 0; i < n * shape.obs_dim; ++i) obs.push_back(scale * rng.Normal());
    for (int i = 0; i < n * shape.act_dim; ++i) noise.push_back(rng.Normal());
    const torch::Tensor obs_tensor =
        torch::from_blob(obs.data(), {n, shape.obs_dim}, torch::kFloat);
    const torch::Tensor noise_tensor =
        torch::from_blob(noise.data(), {n, shape.act_dim}, torch::kFloat);
    torch::NoGradGuard no_grad;
    const SquashedSample expected = actor->Sample(obs_tensor, noise_tensor);

    const size_t size = static_cast<size_t>(n * shape.act_dim);
    std::vector<float> mu(size), log_std(size), action(size), mean_action(size);
    policy.Forward(obs.data(), n, mu.data(), log_std.data());
    const HeadMagnitudes magnitudes = Magnitudes(actor, obs_tensor);
    const torch::Tensor& pre_mu = magnitudes.mu;
    const torch::Tensor pre_action = magnitudes.mu + expected.log_std.exp() * noise_tensor.abs();
    EXPECT_LE(LargestDifference(expected.mu, mu, pre_mu), kTolerance) << "mu, scale " << scale;
    EXPECT_LE(LargestDifference(expected.log_std, log_std, magnitudes.log_std), kTolerance)
        << "log_std, scale " << scale;
    policy.Act(obs.data(), n, noise.data(), action.data(), mean_action.data());
    EXPECT_LE(LargestDifference(expected.action, action, pre_action), kTolerance)
        << "action, scale " << scale;
    EXPECT_LE(LargestDifference(torch::tanh(expected.mu), mean_action, pre_mu), kTolerance)
        << "mean action, scale " << scale;
    policy.Act(obs.data(), n, /*noise=*/nullptr, action.data(), mean_action.data());
    EXPECT_LE(LargestDifference(torch::tanh(expected.mu), action, pre_mu), kTolerance)
        << "deterministic action, scale " << scale;
    if (scale > 1) {
      EXPECT_EQ(expected.log_std.max().item<float>(), 2.0f) << "clamp not reached";
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Shapes, PolicyExportParityTest,
                         ::testing::Values(Shape{"Toy", 2, 1, {64, 64}},
                                           Shape{"Driving", 259, 2, {256, 256}},
                                           Shape{"Uneven", 5, 3, {32, 16, 8}}),
                         [](const ::testing::TestParamInfo<Shape>& info) {
                           return std::string(info.param.name);
                         });

}  // namespace
}  // namespace unthrottle::learner
