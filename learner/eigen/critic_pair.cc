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

// Critic c's rows of the stacked first layer (weight and bias) inside `base`.
template <class Base>
auto InputWeight(const CriticPairLayout& layout, Base* base, int c) {
  const Index h0 = layout.hidden_size(0);
  return WeightOf(base, layout.input).middleRows(c * h0, h0);
}
template <class Base>
auto InputBias(const CriticPairLayout& layout, Base* base, int c) {
  const Index h0 = layout.hidden_size(0);
  return BiasOf(base, layout.input).segment(c * h0, h0);
}

// From dq.col(c) down to the gradient at critic c's first-layer pre-activations (its rows of
// delta[0]), and the parameter gradients of every layer above the first.
void BackToFirstLayer(const CriticPairLayout& layout, const float* theta, int c,
                      const Eigen::Ref<const Eigen::MatrixXf>& dq, CriticActivations& activations,
                      float* gradient, GemmWorkspace& workspace) {
  const Index n = dq.rows();
  const int last = static_cast<int>(activations.hidden.size()) - 1;
  const Index h_last = layout.hidden_size(last);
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
  for (int i = last; i > 0; --i) {
    const Index h_here = layout.hidden_size(i), h_below = layout.hidden_size(i - 1);
    const DenseLayout& layer = layout.hidden[c][i - 1];
    const auto delta_here = Half(activations.delta[i], c, h_here, n);
    const auto in = Half(activations.hidden[i - 1], c, h_below, n);
    AffineGradient(layer, delta_here, in, gradient, workspace);
    ProductThroughRelu(WeightOf(theta, layer).transpose(), delta_here,
                       Half(activations.delta[i - 1], c, h_below, n), in, workspace);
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
  for (int c = 0; c < 2; ++c) {
    activations.routed_delta[c].resize(layers);
    for (size_t i = 0; i < layers; ++i)
      activations.routed_delta[c][i].resize(layout.hidden_size(static_cast<int>(i)), 2 * batch);
    activations.routed_action_grad[c].resize(layout.act_dim, 2 * batch);
    activations.routed[c].resize(2 * static_cast<size_t>(batch));
  }
}

void CriticForward(const CriticPairLayout& layout, const float* theta, int c,
                   const Eigen::Ref<const Eigen::MatrixXf>& obs,
                   const Eigen::Ref<const Eigen::MatrixXf>& action, CriticActivations& activations,
                   GemmWorkspace& workspace) {
  const Index m = obs.cols(), n = action.cols();
  const Index h0 = layout.hidden_size(0);
  const auto weight = InputWeight(layout, theta, c);
  auto first = Half(activations.hidden[0], c, h0, n);
  Affine(weight.leftCols(layout.obs_dim), InputBias(layout, theta, c), obs, first.leftCols(m),
         workspace, /*relu=*/false);
  for (Index column = m; column < n; column += m) first.middleCols(column, m) = first.leftCols(m);
  GemmEpilogue relu;
  relu.relu = true;
  Gemm(weight.rightCols(layout.act_dim), action, first, /*accumulate=*/true, workspace, relu);
  const int layers = static_cast<int>(activations.hidden.size());
  for (int i = 1; i < layers; ++i) {
    const Index h = layout.hidden_size(i), h_below = layout.hidden_size(i - 1);
    const DenseLayout& layer = layout.hidden[c][i - 1];
    auto out = Half(activations.hidden[i], c, h, n);
    Affine(WeightOf(theta, layer), BiasOf(theta, layer),
           Half(activations.hidden[i - 1], c, h_below, n), out, workspace, /*relu=*/true);
  }
  const Index h_last = layout.hidden_size(layers - 1);
  auto q = activations.q.col(c).head(n);
  Gemm(Half(activations.hidden[layers - 1], c, h_last, n).transpose(), OutWeight(layout, theta, c),
       q, /*accumulate=*/false, workspace);
  q.array() += theta[layout.out[c].bias];
}

void CriticParameterGradient(const CriticPairLayout& layout, const float* theta, int c,
                             const Eigen::Ref<const Eigen::MatrixXf>& obs,
                             const Eigen::Ref<const Eigen::MatrixXf>& action,
                             const Eigen::Ref<const Eigen::MatrixXf>& dq,
                             CriticActivations& activations, float* gradient,
                             GemmWorkspace& workspace) {
  BackToFirstLayer(layout, theta, c, dq, activations, gradient, workspace);
  const Index h0 = layout.hidden_size(0);
  const auto delta = Half(activations.delta[0], c, h0, dq.rows());
  auto weight = InputWeight(layout, gradient, c);
  Gemm(delta, obs.transpose(), weight.leftCols(layout.obs_dim), /*accumulate=*/false, workspace);
  Gemm(delta, action.transpose(), weight.rightCols(layout.act_dim), /*accumulate=*/false,
       workspace);
  InputBias(layout, gradient, c) = delta.rowwise().sum();
}

void CriticActionGradient(const CriticPairLayout& layout, const float* theta, int c,
                          const Eigen::Ref<const Eigen::MatrixXf>& dq,
                          CriticActivations& activations, Eigen::Ref<Eigen::MatrixXf> action_grad,
                          GemmWorkspace& workspace) {
  const Index n = dq.rows();
  const int last = static_cast<int>(activations.hidden.size()) - 1;
  std::vector<Index>& routed = activations.routed[c];
  std::vector<Eigen::MatrixXf>& routed_delta = activations.routed_delta[c];
  // Only the columns whose dq reaches this critic, packed to the left.
  Index count = 0;
  for (Index j = 0; j < n; ++j)
    if (dq(j, c) != 0) routed[static_cast<size_t>(count++)] = j;
  if (count == 0) return;
  const Index h_last = layout.hidden_size(last);
  const auto w = OutWeight(layout, theta, c);
  auto top = routed_delta[last].leftCols(count);
  for (Index k = 0; k < count; ++k) {
    const Index j = routed[static_cast<size_t>(k)];
    float* column = &top.coeffRef(0, k);
    Eigen::Map<Eigen::VectorXf>(column, h_last) = w * dq(j, c);
    MaskByPositive(&activations.hidden[last].coeffRef(c * h_last, j), column, h_last);
  }
  for (int i = last; i > 0; --i) {
    const Index h_below = layout.hidden_size(i - 1);
    auto below = routed_delta[i - 1].leftCols(count);
    Gemm(WeightOf(theta, layout.hidden[c][i - 1]).transpose(), routed_delta[i].leftCols(count),
         below, /*accumulate=*/false, workspace);
    for (Index k = 0; k < count; ++k)
      MaskByPositive(
          &activations.hidden[i - 1].coeffRef(c * h_below, routed[static_cast<size_t>(k)]),
          &below.coeffRef(0, k), h_below);
  }
  // This critic's rows of the first layer's action columns.
  auto grad = activations.routed_action_grad[c].leftCols(count);
  Gemm(InputWeight(layout, theta, c).rightCols(layout.act_dim).transpose(),
       routed_delta[0].leftCols(count), grad, /*accumulate=*/false, workspace);
  for (Index k = 0; k < count; ++k) action_grad.col(routed[static_cast<size_t>(k)]) += grad.col(k);
}

SlotRange CriticSlots(const CriticPairLayout& layout, int critic) {
  const size_t half = layout.slots.size() / 2;
  return critic == 0 ? SlotRange{0, half} : SlotRange{half, layout.slots.size()};
}

}  // namespace unthrottle::learner::eigen
