#pragma once
// Comparing the Eigen backend's state with the LibTorch backend's, tensor by tensor.
//
// Relative error of a tensor: max_i |actual_i - expected_i| / max(max_i |expected_i|, floor),
// the largest difference measured against the tensor's own scale (an element-wise ratio
// would blow up on the entries that cross zero, which float rounding moves by an ulp). The
// floor is 1e-3 for parameters and log_alpha (a bias or log_alpha passing zero), 1e-8 for
// Adam's moments (their scale is the gradients').

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "tests/learner/learner_test_util.h"
#include "unthrottle/checkpoint.pb.h"

namespace unthrottle::learner::testing {

constexpr double kParameterFloor = 1e-3;
constexpr double kMomentFloor = 1e-8;

inline double RelativeError(const msg::Tensor& expected, const msg::Tensor& actual,
                            double floor = kMomentFloor) {
  if (expected.data_size() != actual.data_size()) return INFINITY;
  double difference = 0, scale = 0;
  for (int i = 0; i < expected.data_size(); ++i) {
    difference = std::max(difference, std::abs(double(actual.data(i)) - expected.data(i)));
    scale = std::max(scale, std::abs(double(expected.data(i))));
  }
  return difference / std::max(scale, floor);
}

inline double RelativeError(double expected, double actual, double floor = kMomentFloor) {
  return std::abs(actual - expected) / std::max(std::abs(expected), floor);
}

struct TensorError {
  std::string name;  // "critic1.out.weight", "actor_optimizer.exp_avg_sq.actor.mu.bias", ...
  double relative = 0;
};

// The relative error of every parameter tensor and of log_alpha.
inline std::vector<TensorError> ParameterErrors(const ckpt::Checkpoint& expected,
                                                const ckpt::Checkpoint& actual) {
  std::vector<TensorError> errors;
  for (const auto& tensor : expected.parameters())
    errors.push_back(
        {tensor.name(), RelativeError(tensor, FindTensor(actual, tensor.name()), kParameterFloor)});
  errors.push_back(
      {"log_alpha", RelativeError(expected.log_alpha(), actual.log_alpha(), kParameterFloor)});
  return errors;
}

// ParameterErrors, then every Adam moment ("actor_optimizer.<slot>.exp_avg", ...); a tensor
// or slot missing from `actual` counts as infinitely wrong.
inline std::vector<TensorError> StateErrors(const ckpt::Checkpoint& expected,
                                            const ckpt::Checkpoint& actual) {
  std::vector<TensorError> errors = ParameterErrors(expected, actual);
  const struct {
    const char* which;
    const ckpt::OptimizerState& want;
    const ckpt::OptimizerState& got;
  } optimizers[] = {{"actor_optimizer", expected.actor_optimizer(), actual.actor_optimizer()},
                    {"critic_optimizer", expected.critic_optimizer(), actual.critic_optimizer()},
                    {"alpha_optimizer", expected.alpha_optimizer(), actual.alpha_optimizer()}};
  for (const auto& [which, want, got] : optimizers) {
    for (const auto& slot : want.slots()) {
      const ckpt::AdamSlot* match = nullptr;
      for (const auto& other : got.slots())
        if (other.name() == slot.name()) match = &other;
      const std::string name = std::string(which) + "." + slot.name();
      if (match == nullptr || match->step() != slot.step()) {
        errors.push_back({name + ".step", INFINITY});
        continue;
      }
      errors.push_back({name + ".exp_avg", RelativeError(slot.exp_avg(), match->exp_avg())});
      errors.push_back(
          {name + ".exp_avg_sq", RelativeError(slot.exp_avg_sq(), match->exp_avg_sq())});
    }
    if (got.slots_size() != want.slots_size())
      errors.push_back({std::string(which) + ".slots", INFINITY});
  }
  return errors;
}

inline TensorError LargestError(const std::vector<TensorError>& errors) {
  TensorError largest;
  for (const TensorError& error : errors)
    if (!(error.relative <= largest.relative)) largest = error;
  return largest;
}

}  // namespace unthrottle::learner::testing
