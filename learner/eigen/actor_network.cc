#include "learner/eigen/actor_network.h"

#include "learner/eigen/dense_layer.h"

namespace unthrottle::learner::eigen {

void PrepareActivations(const ActorLayout& layout, int batch, ActorActivations& activations) {
  activations.hidden.resize(layout.hidden.size());
  activations.delta.resize(layout.hidden.size());
  for (size_t i = 0; i < layout.hidden.size(); ++i) {
    activations.hidden[i].resize(layout.hidden[i].rows, 2 * batch);
    activations.delta[i].resize(layout.hidden[i].rows, 2 * batch);
  }
  activations.head.resize(layout.head.rows, 2 * batch);
}

void ActorForward(const ActorLayout& layout, const float* theta,
                  const Eigen::Ref<const Eigen::MatrixXf>& obs,
                  const Eigen::Ref<const Eigen::MatrixXf>& next_obs, ActorActivations& activations,
                  GemmWorkspace& workspace) {
  const Eigen::Index batch = obs.cols();
  const DenseLayout& first = layout.hidden[0];
  Eigen::MatrixXf& h0 = activations.hidden[0];
  // The first layer reads the two batch arrays where they are; later layers see 2B columns.
  Affine(WeightOf(theta, first), BiasOf(theta, first), obs, h0.leftCols(batch), workspace,
         /*relu=*/true);
  Affine(WeightOf(theta, first), BiasOf(theta, first), next_obs, h0.rightCols(batch), workspace,
         /*relu=*/true);
  for (size_t i = 1; i < layout.hidden.size(); ++i) {
    Affine(WeightOf(theta, layout.hidden[i]), BiasOf(theta, layout.hidden[i]),
           activations.hidden[i - 1], activations.hidden[i], workspace, /*relu=*/true);
  }
  Affine(WeightOf(theta, layout.head), BiasOf(theta, layout.head), activations.hidden.back(),
         activations.head, workspace, /*relu=*/false);
}

void ActorBackward(const ActorLayout& layout, const float* theta,
                   const Eigen::Ref<const Eigen::MatrixXf>& obs,
                   const Eigen::Ref<const Eigen::MatrixXf>& head_grad,
                   ActorActivations& activations, float* gradient, float* bypass_gradient,
                   GemmWorkspace& workspace) {
  const Eigen::Index batch = obs.cols(), columns = head_grad.cols();
  const bool bypass = columns == 2 * batch;
  // Both column halves ran through the activations of s, columns [0, B) of the forward.
  auto gradients = [&](const DenseLayout& layer, const auto& delta, const auto& in) {
    AffineGradient(layer, delta.leftCols(batch), in, gradient, workspace);
    if (bypass) AffineGradient(layer, delta.rightCols(batch), in, bypass_gradient, workspace);
  };

  // Both halves of a delta pass the ReLUs of s: column j through activation column j mod B.
  const size_t last = layout.hidden.size() - 1;
  gradients(layout.head, head_grad, activations.hidden[last].leftCols(batch));
  ProductThroughRelu(WeightOf(theta, layout.head).transpose(), head_grad,
                     activations.delta[last].leftCols(columns),
                     activations.hidden[last].leftCols(batch), workspace);
  for (size_t i = last; i > 0; --i) {
    const auto current = activations.delta[i].leftCols(columns);
    gradients(layout.hidden[i], current, activations.hidden[i - 1].leftCols(batch));
    ProductThroughRelu(WeightOf(theta, layout.hidden[i]).transpose(), current,
                       activations.delta[i - 1].leftCols(columns),
                       activations.hidden[i - 1].leftCols(batch), workspace);
  }
  gradients(layout.hidden[0], activations.delta[0].leftCols(columns), obs);
}

}  // namespace unthrottle::learner::eigen
