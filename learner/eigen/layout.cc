#include "learner/eigen/layout.h"

#include <stdexcept>

namespace unthrottle::learner::eigen {
namespace {

using Eigen::Index;

void CheckHidden(const std::vector<int>& hidden) {
  if (hidden.empty())
    throw std::invalid_argument("eigen backend: sac.hidden must name at least one layer");
  for (int size : hidden)
    if (size <= 0)
      throw std::invalid_argument("eigen backend: sac.hidden sizes must be positive (got " +
                                  std::to_string(size) + ")");
}

TensorSlot Weight(const std::string& name, Index offset, Index rows, Index cols) {
  return {name + ".weight", offset, {rows, cols}, cols};
}

TensorSlot Bias(const std::string& name, Index offset, Index rows, Index fan_in) {
  return {name + ".bias", offset, {rows}, fan_in};
}

}  // namespace

Index TensorSlot::size() const {
  Index count = 1;
  for (int64_t extent : shape) count *= extent;
  return count;
}

ActorLayout MakeActorLayout(int obs_dim, int act_dim, const std::vector<int>& hidden) {
  CheckHidden(hidden);
  ActorLayout layout;
  layout.obs_dim = obs_dim;
  layout.act_dim = act_dim;
  Index offset = 0;
  Index in = obs_dim;
  for (size_t i = 0; i < hidden.size(); ++i) {
    const std::string name = "hidden." + std::to_string(i);
    DenseLayout layer{offset, offset + hidden[i] * in, hidden[i], in};
    layout.slots.push_back(Weight(name, layer.weight, layer.rows, layer.cols));
    layout.slots.push_back(Bias(name, layer.bias, layer.rows, in));
    layout.hidden.push_back(layer);
    offset = layer.bias + layer.rows;
    in = hidden[i];
  }
  const Index a = act_dim;
  layout.head = {offset, offset + 2 * a * in, 2 * a, in};
  layout.slots.push_back(Weight("mu", layout.head.weight, a, in));
  layout.slots.push_back(Bias("mu", layout.head.bias, a, in));
  layout.slots.push_back(Weight("log_std", layout.head.weight + a * in, a, in));
  layout.slots.push_back(Bias("log_std", layout.head.bias + a, a, in));
  layout.size = layout.head.bias + 2 * a;
  return layout;
}

CriticPairLayout MakeCriticPairLayout(int obs_dim, int act_dim, const std::vector<int>& hidden,
                                      const std::string& prefix) {
  CheckHidden(hidden);
  CriticPairLayout layout;
  layout.obs_dim = obs_dim;
  layout.act_dim = act_dim;
  const Index in = obs_dim + act_dim;
  const Index h0 = hidden[0];
  layout.input = {0, 2 * h0 * in, 2 * h0, in};
  Index offset = layout.input.bias + 2 * h0;
  for (size_t i = 1; i < hidden.size(); ++i) {
    const Index rows = hidden[i], cols = hidden[i - 1];
    for (int c = 0; c < 2; ++c) {
      layout.hidden[c].push_back(
          {offset + c * rows * cols, offset + 2 * rows * cols + c * rows, rows, cols});
    }
    offset += 2 * rows * cols + 2 * rows;
  }
  const Index last = hidden.back();
  for (int c = 0; c < 2; ++c) layout.out[c] = {offset + c * last, offset + 2 * last + c, 1, last};
  layout.size = offset + 2 * last + 2;

  for (int c = 0; c < 2; ++c) {
    const std::string critic = prefix + std::to_string(c + 1) + ".";
    layout.slots.push_back(Weight(critic + "hidden.0", layout.input.weight + c * h0 * in, h0, in));
    layout.slots.push_back(Bias(critic + "hidden.0", layout.input.bias + c * h0, h0, in));
    for (size_t i = 1; i < hidden.size(); ++i) {
      const DenseLayout& layer = layout.hidden[c][i - 1];
      const std::string name = critic + "hidden." + std::to_string(i);
      layout.slots.push_back(Weight(name, layer.weight, layer.rows, layer.cols));
      layout.slots.push_back(Bias(name, layer.bias, layer.rows, layer.cols));
    }
    layout.slots.push_back(Weight(critic + "out", layout.out[c].weight, 1, last));
    layout.slots.push_back(Bias(critic + "out", layout.out[c].bias, 1, last));
  }
  return layout;
}

}  // namespace unthrottle::learner::eigen
