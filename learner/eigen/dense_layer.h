#pragma once
// The passes of one linear layer y = W x + b (W row-major [out, in] inside a flat parameter
// vector) on column-major activations, one column per batch row, and the ReLU between
// layers. Shared by the actor and the critic pair.

#include <Eigen/Core>

#include "learner/eigen/gemm.h"
#include "learner/eigen/layout.h"

namespace unthrottle::learner::eigen {

// out = W in + b, then max(out, 0) when `relu`.
template <class WeightT, class BiasT, class In, class Out>
void Affine(const WeightT& weight, const BiasT& bias, const In& in, Out&& out,
            GemmWorkspace& workspace, bool relu) {
  GemmEpilogue epilogue;
  epilogue.bias = bias.data();
  epilogue.relu = relu;
  Gemm(weight, in, out, /*accumulate=*/false, workspace, epilogue);
}

// out = (W in) masked by the ReLU's backward: 0 where activation(i, j mod activation.cols())
// is not positive.
template <class WeightT, class In, class Out, class Activation>
void ProductThroughRelu(const WeightT& weight, const In& in, Out&& out,
                        const Activation& activation, GemmWorkspace& workspace) {
  GemmEpilogue epilogue;
  epilogue.gate = activation.data();
  epilogue.gate_stride = activation.outerStride();
  epilogue.gate_period = activation.cols();
  Gemm(weight, in, out, /*accumulate=*/false, workspace, epilogue);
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
