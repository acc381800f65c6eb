#include "actors/policy/eigen_policy.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "tests/actors/policy_test_util.h"

namespace unthrottle::actors {
namespace {

// obs (2) -> hidden 2 -> hidden 2 -> mu, log_std (2). Worked by hand for two observations:
//   obs (1, -2): hidden.0 pre (0.5, -4) -> relu (0.5, 0); hidden.1 pre (1, 0.25);
//                mu (0.6, 0.3); log_std pre (1, -30) -> clamped (1, -20).
//   obs (0, 1):  hidden.0 pre (1, 3); hidden.1 pre (5, -2.75) -> relu (5, 0);
//                mu (5.1, 2.3); log_std pre (4, -150) -> clamped (2, -20).
msg::PolicyWeights HandNetwork() {
  msg::PolicyWeights weights;
  weights.set_version(7);
  weights.set_obs_dim(2);
  weights.set_act_dim(2);
  // Deliberately not in layer order: tensors are found by name.
  AddTensor(weights, "mu.weight", {2, 2}, {1, -2, 0.5, 0});
  AddTensor(weights, "mu.bias", {2}, {0.1f, -0.2f});
  AddTensor(weights, "hidden.0.weight", {2, 2}, {1, 0.5f, -1, 2});
  AddTensor(weights, "hidden.0.bias", {2}, {0.5f, 1});
  AddTensor(weights, "hidden.1.weight", {2, 2}, {2, 1, 0, -1});
  AddTensor(weights, "hidden.1.bias", {2}, {0, 0.25f});
  AddTensor(weights, "log_std.weight", {2, 2}, {1, 4, -30, 0});
  AddTensor(weights, "log_std.bias", {2}, {-1, 0});
  return weights;
}

const std::vector<float> kObs = {1, -2, 0, 1};
const std::vector<float> kMu = {0.6f, 0.3f, 5.1f, 2.3f};
const std::vector<float> kLogStd = {1, -20, 2, -20};

TEST(EigenPolicyTest, ForwardMatchesHandComputedNetwork) {
  EigenPolicy policy(HandNetwork());
  EXPECT_EQ(policy.version(), 7u);
  EXPECT_EQ(policy.obs_dim(), 2);
  EXPECT_EQ(policy.act_dim(), 2);
  EXPECT_EQ(policy.num_hidden(), 2);
  std::vector<float> mu(4), log_std(4);
  policy.Forward(kObs.data(), /*n=*/2, mu.data(), log_std.data());
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(mu[i], kMu[i], 1e-6) << i;
    EXPECT_FLOAT_EQ(log_std[i], kLogStd[i]) << i;
  }
}

TEST(EigenPolicyTest, ActIsTanhOfGaussianSampleAndMeanIsTanhMu) {
  EigenPolicy policy(HandNetwork());
  const std::vector<float> noise = {0.5f, -1, -0.25f, 3};
  std::vector<float> action(4), mean_action(4);
  policy.Act(kObs.data(), /*n=*/2, noise.data(), action.data(), mean_action.data());
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(mean_action[i], std::tanh(kMu[i]), 1e-6) << i;
    EXPECT_NEAR(action[i], std::tanh(kMu[i] + std::exp(kLogStd[i]) * noise[i]), 1e-6) << i;
  }
  // The sample differs from the mean where the standard deviation is not negligible.
  EXPECT_GT(std::abs(action[0] - mean_action[0]), 0.1);
}

TEST(EigenPolicyTest, ActWithoutNoiseReturnsTheMeanAction) {
  EigenPolicy policy(HandNetwork());
  std::vector<float> action(4), mean_action(4);
  policy.Act(kObs.data(), /*n=*/2, /*noise=*/nullptr, action.data(), mean_action.data());
  EXPECT_EQ(action, mean_action);
}

TEST(EigenPolicyTest, BatchRowsAreIndependent) {
  EigenPolicy policy(HandNetwork());
  std::vector<float> mu(2), log_std(2);
  policy.Forward(kObs.data() + 2, /*n=*/1, mu.data(), log_std.data());
  EXPECT_NEAR(mu[0], kMu[2], 1e-6);
  EXPECT_NEAR(mu[1], kMu[3], 1e-6);
  EXPECT_FLOAT_EQ(log_std[0], kLogStd[2]);
}

TEST(EigenPolicyTest, NetworkWithoutHiddenLayersIsLinear) {
  msg::PolicyWeights weights;
  weights.set_obs_dim(2);
  weights.set_act_dim(1);
  AddTensor(weights, "mu.weight", {1, 2}, {2, -1});
  AddTensor(weights, "mu.bias", {1}, {0.5f});
  AddTensor(weights, "log_std.weight", {1, 2}, {0, 0});
  AddTensor(weights, "log_std.bias", {1}, {-3});
  EigenPolicy policy(weights);
  float mu = 0, log_std = 0;
  const float obs[2] = {1, 3};
  policy.Forward(obs, 1, &mu, &log_std);
  EXPECT_FLOAT_EQ(mu, -0.5f);
  EXPECT_FLOAT_EQ(log_std, -3);
}

TEST(EigenPolicyTest, LoadReplacesWeightsAndVersion) {
  EigenPolicy policy(HandNetwork());
  policy.Load(ConstantWeights(2, {2, 2}, 2, /*value=*/0.0f, /*version=*/12));
  EXPECT_EQ(policy.version(), 12u);
  std::vector<float> mu(4), log_std(4);
  policy.Forward(kObs.data(), 2, mu.data(), log_std.data());
  for (float v : mu) EXPECT_EQ(v, 0.0f);
  for (float v : log_std) EXPECT_EQ(v, 0.0f);
}

// Expects the constructor to reject `weights` with a message containing `fragment`.
void ExpectRejected(const msg::PolicyWeights& weights, const std::string& fragment) {
  try {
    EigenPolicy policy(weights);
    ADD_FAILURE() << "accepted weights that should fail with '" << fragment << "'";
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find(fragment), std::string::npos) << error.what();
  }
}

msg::Tensor* Find(msg::PolicyWeights& weights, const std::string& name) {
  for (msg::Tensor& tensor : *weights.mutable_tensors()) {
    if (tensor.name() == name) return &tensor;
  }
  return nullptr;
}

TEST(EigenPolicyTest, RejectsWrongWeightShapeNamingTheTensor) {
  msg::PolicyWeights weights = HandNetwork();
  Find(weights, "hidden.1.weight")->set_shape(1, 3);
  ExpectRejected(weights, "tensor 'hidden.1.weight' has shape [2, 3], expected [2, 2]");
}

TEST(EigenPolicyTest, RejectsHeadThatDoesNotFitTheLatent) {
  msg::PolicyWeights weights = HandNetwork();
  msg::Tensor* head = Find(weights, "log_std.weight");
  head->set_shape(1, 1);
  head->mutable_data()->Truncate(2);
  ExpectRejected(weights, "tensor 'log_std.weight' has shape [2, 1], expected [2, 2]");
}

TEST(EigenPolicyTest, RejectsDataSizeThatDoesNotMatchShape) {
  msg::PolicyWeights weights = HandNetwork();
  Find(weights, "mu.bias")->add_data(1);
  ExpectRejected(weights, "tensor 'mu.bias' of shape [2] has 3 values, expected 2");
}

TEST(EigenPolicyTest, RejectsObsDimThatDoesNotMatchFirstLayer) {
  msg::PolicyWeights weights = HandNetwork();
  weights.set_obs_dim(3);
  ExpectRejected(weights, "tensor 'hidden.0.weight' has shape [2, 2], expected [2, 3]");
}

TEST(EigenPolicyTest, RejectsActDimThatDoesNotMatchHeads) {
  msg::PolicyWeights weights = HandNetwork();
  weights.set_act_dim(3);
  ExpectRejected(weights, "tensor 'mu.weight' has shape [2, 2], expected [3, 2]");
}

TEST(EigenPolicyTest, RejectsMissingTensor) {
  msg::PolicyWeights weights = HandNetwork();
  weights.mutable_tensors()->DeleteSubrange(1, 1);  // mu.bias
  ExpectRejected(weights, "missing tensor 'mu.bias'");
}

TEST(EigenPolicyTest, RejectsGapInHiddenLayers) {
  msg::PolicyWeights weights = HandNetwork();
  Find(weights, "hidden.1.weight")->set_name("hidden.2.weight");
  Find(weights, "hidden.1.bias")->set_name("hidden.2.bias");
  ExpectRejected(weights, "missing tensor 'hidden.1.weight'");
}

TEST(EigenPolicyTest, RejectsUnknownTensorName) {
  msg::PolicyWeights weights = HandNetwork();
  AddTensor(weights, "hidden.0.gain", {2}, {1, 1});
  ExpectRejected(weights, "unknown tensor 'hidden.0.gain'");
  weights = HandNetwork();
  AddTensor(weights, "value.weight", {1, 2}, {1, 1});
  ExpectRejected(weights, "unknown tensor 'value.weight'");
}

TEST(EigenPolicyTest, RejectsDuplicateTensor) {
  msg::PolicyWeights weights = HandNetwork();
  AddTensor(weights, "hidden.0.bias", {2}, {0, 0});
  ExpectRejected(weights, "duplicate tensor 'hidden.0.bias'");
}

TEST(EigenPolicyTest, RejectsNonFiniteValue) {
  msg::PolicyWeights weights = HandNetwork();
  Find(weights, "hidden.1.weight")->set_data(3, std::nanf(""));
  ExpectRejected(weights, "tensor 'hidden.1.weight' has a non-finite value at flat index 3");
}

TEST(EigenPolicyTest, RejectsZeroActDim) {
  msg::PolicyWeights weights = HandNetwork();
  weights.set_act_dim(0);
  ExpectRejected(weights, "act_dim is 0");
}

TEST(EigenPolicyTest, ErrorNamesTheWeightsVersion) {
  msg::PolicyWeights weights = HandNetwork();
  weights.set_obs_dim(0);
  ExpectRejected(weights, "PolicyWeights version 7: obs_dim is 0");
}

TEST(EigenPolicyTest, FailedLoadKeepsThePreviousWeights) {
  EigenPolicy policy(HandNetwork());
  msg::PolicyWeights bad = ConstantWeights(2, {2, 2}, 2, /*value=*/0.0f, /*version=*/9);
  Find(bad, "mu.bias")->set_data(0, INFINITY);
  EXPECT_THROW(policy.Load(bad), std::invalid_argument);
  EXPECT_EQ(policy.version(), 7u);
  std::vector<float> mu(4), log_std(4);
  policy.Forward(kObs.data(), 2, mu.data(), log_std.data());
  EXPECT_NEAR(mu[0], kMu[0], 1e-6);
}

}  // namespace
}  // namespace unthrottle::actors
