#include "learner/eigen/critic_pair.h"

#include "learner/eigen/dense_layer.h"

namespace unthrottle::learner::eigen {
namespace {

using Eigen::Index;

// Critic c's rows (h per critic) of stacked activations, first n columns.
Eigen::Block<Eigen::MatrixXf> Half(Eigen::MatrixXf& stacked, int c, Index h, Index n) {
  return stacked.block(c * h, 0, h, n);
}

Eigen::Map<const Eigen::VectorXf> OutWeight(const CriticPairLayout& layout, const float* theta,
                                            int c) {
  return {theta + layout.out[c].weight, layout.out[c].cols};
}

// From dq (n x 2) down to the gradient at the first layer's pre-activations, delta[0], and
// the parameter gradients of every layer above the first.
void BackToFirstLayer(const CriticPairLayout& layout, const float* theta,
                      const Eigen::Ref<const Eigen::MatrixXf>& dq, CriticActivations& activations,
                      float* gradient, GemmWorkspace& workspace) {
  const Index n = dq.rows();
  const int last = static_cast<int>(activations.hidden.size()) - 1;
  const Index h_last = layout.hidden_size(last);
  for (int c = 0; c < 2; ++c) {
    const auto h = Half(activations.hidden[last], c, h_last, n);
    auto delta = Half(activations.delta[last], c, h_last, n);
    const auto w = OutWeight(layout, theta, c);
    for (Index j = 0; j < n; ++j) {
      float* column = &delta.coeffRef(0, j);
      Eigen::Map<Eigen::VectorXf>(column, h_last) = w * dq(j, c);
      MaskByPositive(&h.coeffRef(0, j), column, h_last);
    }
    Gemm(h, dq.col(c), Eigen::Map<Eigen::VectorXf>(gradient + layout.out[c].weight, h_last),
         /*accumulate=*/false, workspace);
    gradient[layout.out[c].bias] = dq.col(c).sum();
  }
  for (int i = last; i > 0; --i) {
    const Index h = layout.hidden_size(i), h_below = layout.hidden_size(i - 1);
    for (int c = 0; c < 2; ++c) {
      const DenseLayout& layer = layout.hidden[c][i - 1];
      const auto delta = Half(activations.delta[i], c, h, n);
      const auto in = Half(activations.hidden[i - 1], c, h_below, n);
      AffineGradient(layer, delta, in, gradient, workspace);
      auto below = Half(activations.delta[i - 1], c, h_below, n);
      Gemm(WeightOf(theta, layer).transpose(), delta, below, /*accumulate=*/false, workspace);
      ReluBackward(in, below);
    }
  }
}

}  // namespace

void PrepareActivations(const CriticPairLayout& layout, int batch, CriticActivations& activations) {
  const size_t layers = layout.hidden[0].size() + 1;
  activations.hidden.resize(layers);
  activations.delta.resize(layers);
  for (size_t i = 0; i < layers; ++i) {
    activations.hidden[i].resize(2 * layout.hidden_size(static_cast<int>(i)), 2 * batch);
    activations.delta[i].resize(2 * layout.hidden_size(static_cast<int>(i)), 2 * batch);
  }
  activations.q.resize(2 * batch, 2);
  activations.routed_delta.resize(layers);
  for (size_t i = 0; i < layers; ++i)
    activations.routed_delta[i].resize(layout.hidden_size(static_cast<int>(i)), 2 * batch);
  activations.routed_action_grad.resize(layout.act_dim, 2 * batch);
  activations.routed.resize(2 * static_cast<size_t>(batch));
}

void CriticForward(const CriticPairLayout& layout, const float* theta,
                   const Eigen::Ref<const Eigen::MatrixXf>& obs,
                   const Eigen::Ref<const Eigen::MatrixXf>& action, CriticActivations& activations,
                   GemmWorkspace& workspace) {
  const Index m = obs.cols(), n = action.cols();
  const auto weight = WeightOf(theta, layout.input);
  auto first = activations.hidden[0].leftCols(n);
  Affine(weight.leftCols(layout.obs_dim), BiasOf(theta, layout.input), obs, first.leftCols(m),
         workspace);
  for (Index column = m; column < n; column += m) first.middleCols(column, m) = first.leftCols(m);
  Gemm(weight.rightCols(layout.act_dim), action, first, /*accumulate=*/true, workspace);
  Relu(first);
  const int layers = static_cast<int>(activations.hidden.size());
  for (int i = 1; i < layers; ++i) {
    const Index h = layout.hidden_size(i), h_below = layout.hidden_size(i - 1);
    for (int c = 0; c < 2; ++c) {
      const DenseLayout& layer = layout.hidden[c][i - 1];
      auto out = Half(activations.hidden[i], c, h, n);
      Affine(WeightOf(theta, layer), BiasOf(theta, layer),
             Half(activations.hidden[i - 1], c, h_below, n), out, workspace);
      Relu(out);
    }
  }
  const Index h_last = layout.hidden_size(layers - 1);
  for (int c = 0; c < 2; ++c) {
    auto q = activations.q.col(c).head(n);
    Gemm(Half(activations.hidden[layers - 1], c, h_last, n).transpose(),
         OutWeight(layout, theta, c), q, /*accumulate=*/false, workspace);
    q.array() += theta[layout.out[c].bias];
  }
}

void CriticParameterGradient(const CriticPairLayout& layout, const float* theta,
                             const Eigen::Ref<const Eigen::MatrixXf>& obs,
                             const Eigen::Ref<const Eigen::MatrixXf>& action,
                             const Eigen::Ref<const Eigen::MatrixXf>& dq,
                             CriticActivations& activations, float* gradient,
                             GemmWorkspace& workspace) {
  BackToFirstLayer(layout, theta, dq, activations, gradient, workspace);
  const auto delta = activations.delta[0].leftCols(dq.rows());
  auto weight = WeightOf(gradient, layout.input);
  Gemm(delta, obs.transpose(), weight.leftCols(layout.obs_dim), /*accumulate=*/false, workspace);
  Gemm(delta, action.transpose(), weight.rightCols(layout.act_dim), /*accumulate=*/false,
       workspace);
  BiasOf(gradient, layout.input) = delta.rowwise().sum();
}

void CriticActionGradient(const CriticPairLayout& layout, const float* theta,
                          const Eigen::Ref<const Eigen::MatrixXf>& dq,
                          CriticActivations& activations, Eigen::Ref<Eigen::MatrixXf> action_grad,
                          GemmWorkspace& workspace) {
  const Index n = dq.rows();
  const int last = static_cast<int>(activations.hidden.size()) - 1;
  std::vector<Index>& routed = activations.routed;
  action_grad.setZero();
  for (int c = 0; c < 2; ++c) {
    // Only the columns whose dq reaches this critic, packed to the left: where min(Q1, Q2)
    // picks one critic per column, each critic's backward runs on its own columns only.
    Index count = 0;
    for (Index j = 0; j < n; ++j)
      if (dq(j, c) != 0) routed[static_cast<size_t>(count++)] = j;
    if (count == 0) continue;
    const Index h_last = layout.hidden_size(last);
    const auto w = OutWeight(layout, theta, c);
    auto top = activations.routed_delta[last].leftCols(count);
    for (Index k = 0; k < count; ++k) {
      const Index j = routed[static_cast<size_t>(k)];
      float* column = &top.coeffRef(0, k);
      Eigen::Map<Eigen::VectorXf>(column, h_last) = w * dq(j, c);
      MaskByPositive(&activations.hidden[last].coeffRef(c * h_last, j), column, h_last);
    }
    for (int i = last; i > 0; --i) {
      const Index h_below = layout.hidden_size(i - 1);
      auto below = activations.routed_delta[i - 1].leftCols(count);
      Gemm(WeightOf(theta, layout.hidden[c][i - 1]).transpose(),
           activations.routed_delta[i].leftCols(count), below, /*accumulate=*/false, workspace);
      for (Index k = 0; k < count; ++k)
        MaskByPositive(
            &activations.hidden[i - 1].coeffRef(c * h_below, routed[static_cast<size_t>(k)]),
            &below.coeffRef(0, k), h_below);
    }
    // This critic's rows of the first layer's action columns.
    const Index h0 = layout.hidden_size(0);
    auto grad = activations.routed_action_grad.leftCols(count);
    Gemm(
        WeightOf(theta, layout.input).block(c * h0, layout.obs_dim, h0, layout.act_dim).transpose(),
        activations.routed_delta[0].leftCols(count), grad, /*accumulate=*/false, workspace);
    for (Index k = 0; k < count; ++k)
      action_grad.col(routed[static_cast<size_t>(k)]) += grad.col(k);
  }
}

}  // namespace unthrottle::learner::eigen
