#pragma once
// Matrix products that never allocate: Eigen's own GEMM kernel (gebp, AVX2 + FMA on this
// build) driven with packing buffers that a GemmWorkspace owns. Eigen's product expressions
// allocate those buffers on the heap for every product above 128 KiB of packed operand
// (e.g. 256 x 256 x 256), which is every layer of the driving network.
//
// Products with at most 4 result rows or columns (heads, Q outputs, the action columns) go to
// Eigen's matrix-vector kernels instead, which suit them better; products with 64 result rows
// (the toy networks) to gemm64.h's kernel, which computes the same bits without packing.
//
// Operands are any Eigen objects with direct access and unit inner stride, in either storage
// order: matrices, maps, blocks of them and their transposes. Uses Eigen 3.4's internal
// general_matrix_matrix_product, general_matrix_vector_product and level3_blocking, which
// Eigen's product expressions use too.

#include <Eigen/Core>
#include <stdexcept>
#include <vector>

namespace unthrottle::learner::eigen {

class WorkerPool;

// The packing buffers of the products, one set per thread, and the pool that large products
// split over. Reserve once for the largest operand; a product whose packed blocks would not
// fit throws std::logic_error rather than allocate.
//
// With a pool of T > 1 threads, a large product (see gemm.cc) splits its result's columns
// into T ranges, each thread computing its range as a product of its own. Every element is
// then computed by the same sequence of floating-point operations as on one thread: the
// ranges start at multiples of the kernel's column group (4) and use the whole product's
// blocking (the k, row and column block sizes Eigen chooses for m x n x k), so each column
// sees the same depth blocks, row kernels and accumulation order whatever T is. Nothing is
// ever split along k, the reduction.
class GemmWorkspace {
 public:
  // Room for products whose operands have at most `floats` elements each, on every thread.
  void Reserve(Eigen::Index floats);
  // Large products split over `pool` from now on (nullptr: the calling thread only). The pool
  // must outlive its use here; buffers for its threads are reserved at the current capacity.
  void SetPool(WorkerPool* pool);
  WorkerPool* pool() const { return pool_; }
  Eigen::Index capacity() const { return capacity_; }
  float* packed_lhs(int thread = 0) { return buffers_[static_cast<size_t>(thread)].lhs.data(); }
  float* packed_rhs(int thread = 0) { return buffers_[static_cast<size_t>(thread)].rhs.data(); }

 private:
  struct Buffers {
    Eigen::VectorXf lhs, rhs;
  };
  void Resize();
  std::vector<Buffers> buffers_ = std::vector<Buffers>(1);
  Eigen::Index capacity_ = 0;
  WorkerPool* pool_ = nullptr;
};

// What a product stores at result element (i, j) (column-major results only), from its sum
// s = (a b)(i, j):
//   x = s + bias[i]  with a bias (the product must not accumulate), else s + the old c(i, j)
//       when accumulating, else s;
//   x = max(x, 0)    with `relu`;
//   x = gate(i, j mod gate_period) > 0 ? x : 0   with a gate (the ReLU's backward through the
//       activations `gate`, element (i, j) at gate[i + j * gate_stride]);
// exactly what a product followed by those passes over its result stores, in one pass where
// the kernel allows (gemm64.h) and in those passes, per column range of a split, otherwise.
struct GemmEpilogue {
  const float* bias = nullptr;
  bool relu = false;
  const float* gate = nullptr;
  Eigen::Index gate_stride = 0;
  Eigen::Index gate_period = 0;
  bool empty() const { return bias == nullptr && !relu && gate == nullptr; }
};

// values[i] = activation[i] > 0 ? values[i] : 0, the ReLU's backward from its output (as
// LibTorch's threshold_backward). A plain loop, written so that the compiler emits
// compare-and-mask vector code (Eigen 3.4's select is scalar and branches).
inline void MaskByPositive(const float* __restrict activation, float* __restrict values,
                           Eigen::Index count) {
  for (Eigen::Index i = 0; i < count; ++i) {
    const float kept = values[i];
    values[i] = activation[i] > 0.0f ? kept : 0.0f;
  }
}

// One operand in memory: element (i, j) at data[i * stride + j] when row-major, else at
// data[i + j * stride].
struct GemmOperand {
  const float* data;
  Eigen::Index stride;
  bool row_major;
};

// c (m x n, column-major, column stride ldc) = a (m x k) * b (k x n), plus the old c when
// `accumulate`, through `epilogue`.
void GemmColumnMajor(Eigen::Index m, Eigen::Index n, Eigen::Index k, GemmOperand a, GemmOperand b,
                     float* c, Eigen::Index ldc, bool accumulate, GemmWorkspace& workspace,
                     const GemmEpilogue& epilogue = {});

namespace internal {

template <class Operand>
GemmOperand Describe(const Eigen::DenseBase<Operand>& operand) {
  if (operand.innerStride() != 1) throw std::logic_error("Gemm: operand without unit inner stride");
  return {operand.derived().data(), operand.outerStride(), bool(Operand::IsRowMajor)};
}

inline GemmOperand Transposed(GemmOperand operand) {
  return {operand.data, operand.stride, !operand.row_major};
}

}  // namespace internal

// dst = lhs * rhs (accumulate = false) or dst += lhs * rhs (accumulate = true), through
// `epilogue` (column-major dst only). dst must not overlap either operand, nor the gate.
// Throws std::logic_error when the shapes do not fit.
template <class Lhs, class Rhs, class Dst>
void Gemm(const Eigen::DenseBase<Lhs>& lhs, const Eigen::DenseBase<Rhs>& rhs,
          const Eigen::DenseBase<Dst>& dst, bool accumulate, GemmWorkspace& workspace,
          const GemmEpilogue& epilogue = {}) {
  Dst& out = const_cast<Dst&>(dst.derived());
  if (lhs.cols() != rhs.rows() || out.rows() != lhs.rows() || out.cols() != rhs.cols())
    throw std::logic_error("Gemm: shapes do not fit");
  if (out.innerStride() != 1) throw std::logic_error("Gemm: result without unit inner stride");
  if (Dst::IsRowMajor && !epilogue.empty())
    throw std::logic_error("Gemm: an epilogue needs a column-major result");
  if (epilogue.bias != nullptr && accumulate)
    throw std::logic_error("Gemm: a bias replaces the old result; do not accumulate as well");
  const GemmOperand a = internal::Describe(lhs);
  const GemmOperand b = internal::Describe(rhs);
  if (Dst::IsRowMajor) {
    // A row-major result is the column-major result of the transposed product b^T a^T.
    GemmColumnMajor(out.cols(), out.rows(), lhs.cols(), internal::Transposed(b),
                    internal::Transposed(a), out.data(), out.outerStride(), accumulate, workspace);
  } else {
    GemmColumnMajor(out.rows(), out.cols(), lhs.cols(), a, b, out.data(), out.outerStride(),
                    accumulate, workspace, epilogue);
  }
}

}  // namespace unthrottle::learner::eigen
