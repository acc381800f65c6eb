#pragma once
// Where every parameter of the SAC networks lives in the Eigen backend: each network (the
// actor, the pair of online critics, the pair of target critics) is one flat float vector,
// so Adam and Polyak averaging are single passes, and its tensors keep the LibTorch
// backend's names and row-major layouts, so checkpoints and policy exports are the same.
//
// Within a vector, tensors that are used together are adjacent so that one product serves
// both:
// - actor: "mu.weight" [A, h] directly followed by "log_std.weight" [A, h] is one [2A, h]
//   head; the biases likewise.
// - critic pair: both critics' first layers [h0, obs + act] are one [2 h0, obs + act]
//   matrix (critic1's rows first), their biases one [2 h0] vector; deeper layers of the two
//   critics sit side by side per layer.

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

namespace unthrottle::learner::eigen {

// A linear layer y = W x + b inside a flat vector: W row-major [rows, cols] at `weight`, b
// [rows] at `bias`.
struct DenseLayout {
  Eigen::Index weight = 0;
  Eigen::Index bias = 0;
  Eigen::Index rows = 0;
  Eigen::Index cols = 0;
};

// One named tensor of a network, as LibTorch's named_parameters() lists it.
struct TensorSlot {
  std::string name;            // "hidden.0.weight", "critic2.out.bias", ...
  Eigen::Index offset = 0;     // first element in the flat vector
  std::vector<int64_t> shape;  // [out, in] for a weight, [out] for a bias
  Eigen::Index fan_in = 0;     // input features of the layer it belongs to
  Eigen::Index size() const;
};

// obs -> hidden[0] -> ... -> hidden[L-1] -> (mu, log_std), L >= 1.
struct ActorLayout {
  int obs_dim = 0;
  int act_dim = 0;
  std::vector<DenseLayout> hidden;
  DenseLayout head;  // [2A, hidden.back()]: mu rows, then log_std rows
  // In LibTorch's order: hidden.<i>.weight, hidden.<i>.bias, ..., mu.weight, mu.bias,
  // log_std.weight, log_std.bias (no "actor." prefix).
  std::vector<TensorSlot> slots;
  Eigen::Index size = 0;
};

// Two critics concat(obs, act) -> hidden[0] -> ... -> hidden[L-1] -> 1, L >= 1.
struct CriticPairLayout {
  int obs_dim = 0;
  int act_dim = 0;
  DenseLayout input;                   // [2 h0, obs + act], critic1's rows first
  std::vector<DenseLayout> hidden[2];  // layers 1..L-1 of critic1 and of critic2
  DenseLayout out[2];                  // [1, h_{L-1}] of critic1 and of critic2
  // critic1's tensors in LibTorch's order ("critic1.hidden.0.weight", ..., "critic1.out.bias"),
  // then critic2's; the prefix is "critic" or "target".
  std::vector<TensorSlot> slots;
  Eigen::Index size = 0;
  Eigen::Index hidden_size(int layer) const {  // h_layer of one critic
    return layer == 0 ? input.rows / 2 : hidden[0][layer - 1].rows;
  }
};

// Views of a layer inside a flat vector.
using RowMajorMatrixXf = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
inline Eigen::Map<const RowMajorMatrixXf> WeightOf(const float* base, const DenseLayout& layer) {
  return {base + layer.weight, layer.rows, layer.cols};
}
inline Eigen::Map<RowMajorMatrixXf> WeightOf(float* base, const DenseLayout& layer) {
  return {base + layer.weight, layer.rows, layer.cols};
}
inline Eigen::Map<const Eigen::VectorXf> BiasOf(const float* base, const DenseLayout& layer) {
  return {base + layer.bias, layer.rows};
}
inline Eigen::Map<Eigen::VectorXf> BiasOf(float* base, const DenseLayout& layer) {
  return {base + layer.bias, layer.rows};
}

// Throws std::invalid_argument when `hidden` is empty or a size is not positive.
ActorLayout MakeActorLayout(int obs_dim, int act_dim, const std::vector<int>& hidden);
// Slot names start with prefix + "1." and prefix + "2." ("critic", "target"); the offsets do
// not depend on the prefix. Throws as MakeActorLayout does.
CriticPairLayout MakeCriticPairLayout(int obs_dim, int act_dim, const std::vector<int>& hidden,
                                      const std::string& prefix);

}  // namespace unthrottle::learner::eigen
