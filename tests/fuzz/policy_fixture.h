#pragma once
// A well-formed actor network for the toy's spaces (obs 2, act 1, one hidden layer of 4),
// for the policy fuzz targets and their seeds.

#include <cstdint>
#include <string>

#include "unthrottle/messages.pb.h"

namespace unthrottle::fuzz {

inline constexpr int kPolicyObsDim = 2;
inline constexpr int kPolicyActDim = 1;

inline void AddTensor(msg::PolicyWeights& weights, const std::string& name, int64_t rows,
                      int64_t columns, float scale) {
  msg::Tensor* tensor = weights.add_tensors();
  tensor->set_name(name);
  tensor->add_shape(rows);
  if (columns > 0) tensor->add_shape(columns);
  const int64_t count = rows * (columns > 0 ? columns : 1);
  for (int64_t i = 0; i < count; ++i) tensor->add_data(scale * static_cast<float>((i * 7) % 5 - 2));
}

inline msg::PolicyWeights ToyPolicyWeights(uint64_t version) {
  constexpr int kHidden = 4;
  msg::PolicyWeights weights;
  weights.set_version(version);
  weights.set_obs_dim(kPolicyObsDim);
  weights.set_act_dim(kPolicyActDim);
  AddTensor(weights, "hidden.0.weight", kHidden, kPolicyObsDim, 0.5f);
  AddTensor(weights, "hidden.0.bias", kHidden, 0, 0.1f);
  AddTensor(weights, "mu.weight", kPolicyActDim, kHidden, 0.25f);
  AddTensor(weights, "mu.bias", kPolicyActDim, 0, 0.0f);
  AddTensor(weights, "log_std.weight", kPolicyActDim, kHidden, 0.1f);
  AddTensor(weights, "log_std.bias", kPolicyActDim, 0, -1.0f);
  return weights;
}

}  // namespace unthrottle::fuzz
