// Built with EIGEN_RUNTIME_NO_MALLOC (eigen_policy.cc included), so that Eigen reports any heap
// allocation it makes while allocation is switched off.

#include <gtest/gtest.h>

#include <vector>

#include "actors/policy/eigen_policy.h"
#include "tests/actors/policy_test_util.h"

namespace unthrottle::actors {
namespace {

class EigenPolicyAllocationTest : public testing::TestWithParam<int> {};

TEST_P(EigenPolicyAllocationTest, ActDoesNotAllocateAfterWarmUp) {
  // The driving network's size: the largest a step evaluates.
  const int n = GetParam(), obs_dim = 32, act_dim = 2;
  EigenPolicy policy(ConstantWeights(obs_dim, {256, 256}, act_dim, /*value=*/0.001f));
  const std::vector<float> obs(static_cast<size_t>(n) * obs_dim, 0.5f);
  const std::vector<float> noise(static_cast<size_t>(n) * act_dim, 0.1f);
  std::vector<float> action(noise.size()), mean_action(noise.size()), log_std(noise.size());
  policy.Act(obs.data(), n, noise.data(), action.data(), mean_action.data());
  Eigen::internal::set_is_malloc_allowed(false);
  for (int step = 0; step < 3; ++step) {
    policy.Act(obs.data(), n, noise.data(), action.data(), mean_action.data());
    policy.Forward(obs.data(), n, action.data(), log_std.data());
  }
  Eigen::internal::set_is_malloc_allowed(true);
}

TEST(EigenPolicyAllocationTest, LoadWithUnchangedShapesReusesEigenStorage) {
  EigenPolicy policy(ConstantWeights(/*obs_dim=*/8, {64, 64}, /*act_dim=*/1, /*value=*/0.1f));
  const msg::PolicyWeights next =
      ConstantWeights(/*obs_dim=*/8, {64, 64}, /*act_dim=*/1, /*value=*/0.2f, /*version=*/1);
  Eigen::internal::set_is_malloc_allowed(false);
  policy.Load(next);
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_EQ(policy.version(), 1u);
}

INSTANTIATE_TEST_SUITE_P(BatchSizes, EigenPolicyAllocationTest, testing::Values(1, 4, 16, 64, 256));

}  // namespace
}  // namespace unthrottle::actors
