#pragma once
// Building PolicyWeights messages in tests.

#include <string>
#include <vector>

#include "unthrottle/messages.pb.h"

namespace unthrottle::actors {

inline void AddTensor(msg::PolicyWeights& weights, const std::string& name,
                      const std::vector<int64_t>& shape, const std::vector<float>& data) {
  msg::Tensor* tensor = weights.add_tensors();
  tensor->set_name(name);
  for (int64_t d : shape) tensor->add_shape(d);
  for (float v : data) tensor->add_data(v);
}

// A network of the given sizes whose every weight and bias is `value`.
inline msg::PolicyWeights ConstantWeights(int obs_dim, const std::vector<int>& hidden, int act_dim,
                                          float value, uint64_t version = 0) {
  msg::PolicyWeights weights;
  weights.set_version(version);
  weights.set_obs_dim(obs_dim);
  weights.set_act_dim(act_dim);
  int in = obs_dim;
  for (size_t i = 0; i < hidden.size(); ++i) {
    const std::string prefix = "hidden." + std::to_string(i) + ".";
    AddTensor(weights, prefix + "weight", {hidden[i], in},
              std::vector<float>(static_cast<size_t>(hidden[i]) * in, value));
    AddTensor(weights, prefix + "bias", {hidden[i]}, std::vector<float>(hidden[i], value));
    in = hidden[i];
  }
  for (const char* head : {"mu", "log_std"}) {
    AddTensor(weights, std::string(head) + ".weight", {act_dim, in},
              std::vector<float>(static_cast<size_t>(act_dim) * in, value));
    AddTensor(weights, std::string(head) + ".bias", {act_dim}, std::vector<float>(act_dim, value));
  }
  return weights;
}

// A network whose outputs do not depend on the observation: every weight is 0, so
// mu = mu_bias and log_std = log_std_bias on every dimension.
inline msg::PolicyWeights HeadBiasWeights(int obs_dim, int act_dim, float mu_bias,
                                          float log_std_bias, uint64_t version = 0) {
  msg::PolicyWeights weights = ConstantWeights(obs_dim, {4}, act_dim, /*value=*/0.0f, version);
  for (msg::Tensor& tensor : *weights.mutable_tensors()) {
    if (tensor.name() == "mu.bias") {
      for (float& v : *tensor.mutable_data()) v = mu_bias;
    } else if (tensor.name() == "log_std.bias") {
      for (float& v : *tensor.mutable_data()) v = log_std_bias;
    }
  }
  return weights;
}

}  // namespace unthrottle::actors
