#pragma once
// The passes of one linear layer y = W x + b (W row-major [out, in] inside a flat parameter
// vector) on column-major activations, one column per batch row, and the ReLU between
// layers. Shared by the actor and the critic pair.

#include <Eigen/Core>

#include "learner/eigen/gemm.h"
#include "learner/eigen/layout.h"

namespace unthrottle::learner::eigen {

// out = W in + b.
template <class WeightT, class BiasT, class In, class Out>
void Affine(const WeightT& weight, const BiasT& bias, const In& in, Out&& out,
            GemmWorkspace& workspace) {
  out.colwise() = bias;
  Gemm(weight, in, out, /*accumulate=*/true, workspace);
}

// x = max(x, 0) in place.
template <class X>
void Relu(X&& x) {
  x = x.cwiseMax(0.0f);
}

// delta = activation > 0 ? delta : 0, the ReLU's backward from its output (as LibTorch's
// threshold_backward). Plain loops per column, written so that the compiler emits
// compare-and-mask vector code (Eigen 3.4's select is scalar and branches).
inline void MaskByPositive(const float* __restrict activation, float* __restrict values,
                           Eigen::Index count) {
  for (Eigen::Index i = 0; i < count; ++i) {
    const float kept = values[i];
    values[i] = activation[i] > 0.0f ? kept : 0.0f;
  }
}

template <class Delta, class Activation>
void ReluBackward(const Activation& activation, Delta&& delta) {
  for (Eigen::Index j = 0; j < delta.cols(); ++j) {
    MaskByPositive(&activation.coeffRef(0, j), &delta.coeffRef(0, j), delta.rows());
  }
}

// dLoss/dW = delta in^T and dLoss/db = sum over columns of delta, written into `gradient`
// (the parameter vector's layout) at `layer`'s place.
template <class Delta, class In>
void AffineGradient(const DenseLayout& layer, const Delta& delta, const In& in, float* gradient,
                    GemmWorkspace& workspace) {
  Gemm(delta, in.transpose(), WeightOf(gradient, layer), /*accumulate=*/false, workspace);
  BiasOf(gradient, layer) = delta.rowwise().sum();
}

}  // namespace unthrottle::learner::eigen
