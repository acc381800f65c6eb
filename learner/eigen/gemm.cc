#include "learner/eigen/gemm.h"

#include <Eigen/Dense>
#include <algorithm>

#include "learner/eigen/gemm64.h"
#include "learner/eigen/worker_pool.h"

namespace unthrottle::learner::eigen {
namespace {

using Eigen::Index;

// Eigen's blocking for the product m x n x k (the sizes its product expressions would
// choose), with the packed blocks placed in one thread's buffers instead of on the heap or
// the stack. A thread computing some of the product's columns uses the whole product's sizes.
class WorkspaceBlocking : public Eigen::internal::level3_blocking<float, float> {
 public:
  WorkspaceBlocking(Index m, Index n, Index k, GemmWorkspace& workspace, int thread) {
    m_mc = m;
    m_nc = n;
    m_kc = k;
    Eigen::internal::computeProductBlockingSizes<float, float, 1>(m_kc, m_mc, m_nc,
                                                                  /*num_threads=*/Index{1});
    // The blocks never exceed the operands: kc <= k, mc <= m, nc <= n.
    if (m_kc * m_mc > workspace.capacity() || m_kc * m_nc > workspace.capacity())
      throw std::logic_error("Gemm: product larger than its workspace was reserved for");
    m_blockA = workspace.packed_lhs(thread);
    m_blockB = workspace.packed_rhs(thread);
  }
};

// gebp's column group: it computes 4 result columns at a time and the last n mod 4 (of each
// column block, whose size is a multiple of 4) one by one, with other kernels.
constexpr Index kColumnGroup = 4;

// Products with fewer multiply-adds stay on one thread: splitting them costs more (the other
// thread's claim, packing the left operand twice) than it saves. Alone, a 256 x 256 x 256
// product runs 1.5x faster on 2 threads and 256 x 512 x 259 1.7x (measured here); this bound
// lets every product of the driving actor split. The toy networks never reach it: the backend
// keeps them on one thread (ThreadsPay, sac_step.h).
constexpr double kParallelMultiplyAdds = 2e5;

// Products with at most this many result rows or columns go to the matrix-vector kernels,
// which suit them better than gebp's 24 x 4 register blocks.
constexpr Index kSkinny = 4;

// res += a x for a (m x k), x with element l at x[l * x_incr] and res with element i at
// res[i * res_incr]. The workspace holds a contiguous copy of x or res where a kernel needs one.
void Gemv(Index m, Index k, GemmOperand a, const float* x, Index x_incr, float* res, Index res_incr,
          GemmWorkspace& workspace) {
  using Eigen::internal::const_blas_data_mapper;
  using Eigen::internal::general_matrix_vector_product;
  if (k > workspace.capacity() || m > workspace.capacity())
    throw std::logic_error("Gemm: product larger than its workspace was reserved for");
  if (a.row_major) {
    if (x_incr != 1) {
      float* copy = workspace.packed_rhs();
      for (Index l = 0; l < k; ++l) copy[l] = x[l * x_incr];
      x = copy;
    }
    using LhsMapper = const_blas_data_mapper<float, Index, Eigen::RowMajor>;
    using RhsMapper = const_blas_data_mapper<float, Index, Eigen::ColMajor>;
    general_matrix_vector_product<Index, float, LhsMapper, Eigen::RowMajor, false, float, RhsMapper,
                                  false>::run(m, k, LhsMapper(a.data, a.stride), RhsMapper(x, 1),
                                              res, res_incr, 1.0f);
    return;
  }
  float* out = res;
  if (res_incr != 1) {
    out = workspace.packed_lhs();
    for (Index i = 0; i < m; ++i) out[i] = res[i * res_incr];
  }
  using LhsMapper = const_blas_data_mapper<float, Index, Eigen::ColMajor>;
  using RhsMapper = const_blas_data_mapper<float, Index, Eigen::RowMajor>;
  general_matrix_vector_product<Index, float, LhsMapper, Eigen::ColMajor, false, float, RhsMapper,
                                false>::run(m, k, LhsMapper(a.data, a.stride), RhsMapper(x, x_incr),
                                            out, 1, 1.0f);
  if (res_incr != 1)
    for (Index i = 0; i < m; ++i) res[i * res_incr] = out[i];
}

// Columns [first, first + n) of c (m rows) set to the epilogue's bias, or zeroed when the
// product does not accumulate, before a product that accumulates into them.
void Prefill(const GemmEpilogue& epilogue, Index m, Index first, Index n, float* c, Index ldc,
             bool accumulate) {
  for (Index j = first; j < first + n; ++j) {
    if (epilogue.bias != nullptr)
      std::copy_n(epilogue.bias, m, c + j * ldc);
    else if (!accumulate)
      std::fill_n(c + j * ldc, m, 0.0f);
  }
}

// The epilogue's passes after the product over columns [first, first + n) of c (m rows).
void Finish(const GemmEpilogue& epilogue, Index m, Index first, Index n, float* c, Index ldc) {
  if (epilogue.relu) {
    Eigen::Map<Eigen::MatrixXf, 0, Eigen::OuterStride<>> columns(c + first * ldc, m, n,
                                                                 Eigen::OuterStride<>(ldc));
    columns = columns.cwiseMax(0.0f);
  }
  if (epilogue.gate != nullptr)
    for (Index j = first; j < first + n; ++j)
      MaskByPositive(epilogue.gate + (j % epilogue.gate_period) * epilogue.gate_stride, c + j * ldc,
                     m);
}

// Columns [first, first + n) of c = a b for a (m x k), through `epilogue`, where the whole
// product has `total_n` columns, on pool thread `thread`.
template <int LhsOrder, int RhsOrder>
void RunColumns(Index m, Index total_n, Index k, Index first, Index n, GemmOperand a, GemmOperand b,
                float* c, Index ldc, bool accumulate, const GemmEpilogue& epilogue,
                GemmWorkspace& workspace, int thread) {
  if (n == 0) return;
  if (Gemm64Applies(m, total_n, k)) {
    // The same bound as Eigen's packed blocks (kc = k, mc <= m, nc <= total_n), so that a
    // workspace reserved for one path serves the other.
    if (k * std::max(m, total_n) > workspace.capacity())
      throw std::logic_error("Gemm: product larger than its workspace was reserved for");
    const bool b_rows = RhsOrder == Eigen::RowMajor;
    Gemm64(first, n, k, a.data, a.stride, LhsOrder == Eigen::RowMajor, b.data,
           b_rows ? b.stride : 1, b_rows ? 1 : b.stride, c, ldc, accumulate, epilogue,
           workspace.packed_lhs(thread));
    return;
  }
  // Prefilled here, by the thread that computes these columns, so that they stay in its cache.
  Prefill(epilogue, m, first, n, c, ldc, accumulate);
  WorkspaceBlocking blocking(m, total_n, k, workspace, thread);
  const float* b_columns = b.data + first * (RhsOrder == Eigen::RowMajor ? 1 : b.stride);
  Eigen::internal::general_matrix_matrix_product<Index, float, LhsOrder, false, float, RhsOrder,
                                                 false, Eigen::ColMajor, 1>::run(m, n, k, a.data,
                                                                                 a.stride,
                                                                                 b_columns,
                                                                                 b.stride,
                                                                                 c + first * ldc, 1,
                                                                                 ldc, 1.0f,
                                                                                 blocking);
  Finish(epilogue, m, first, n, c, ldc);
}

template <int LhsOrder, int RhsOrder>
void Run(Index m, Index n, Index k, GemmOperand a, GemmOperand b, float* c, Index ldc,
         bool accumulate, const GemmEpilogue& epilogue, GemmWorkspace& workspace) {
  WorkerPool* pool = workspace.pool();
  const bool split = pool != nullptr && pool->threads() > 1 && n >= 2 * kColumnGroup &&
                     static_cast<double>(m) * static_cast<double>(n) * static_cast<double>(k) >=
                         kParallelMultiplyAdds;
  if (!split)
    return RunColumns<LhsOrder, RhsOrder>(m, n, k, 0, n, a, b, c, ldc, accumulate, epilogue,
                                          workspace, 0);
  const int parts = pool->threads();
  pool->Run(parts, [&](int part, int thread) {
    const IndexRange columns = SplitRange(n, kColumnGroup, parts, part);
    RunColumns<LhsOrder, RhsOrder>(m, n, k, columns.begin, columns.end - columns.begin, a, b, c,
                                   ldc, accumulate, epilogue, workspace, thread);
  });
}

}  // namespace

void GemmWorkspace::Reserve(Index floats) {
  if (floats <= capacity_) return;
  capacity_ = floats;
  Resize();
}

void GemmWorkspace::SetPool(WorkerPool* pool) {
  pool_ = pool;
  buffers_.resize(pool == nullptr ? 1 : static_cast<size_t>(pool->threads()));
  Resize();
}

void GemmWorkspace::Resize() {
  for (Buffers& buffers : buffers_) {
    buffers.lhs.resize(capacity_);
    buffers.rhs.resize(capacity_);
  }
}

void GemmColumnMajor(Index m, Index n, Index k, GemmOperand a, GemmOperand b, float* c, Index ldc,
                     bool accumulate, GemmWorkspace& workspace, const GemmEpilogue& epilogue) {
  if (m == 0 || n == 0) return;
  const bool skinny = n <= kSkinny || m <= kSkinny;
  if (k == 0 || skinny) {
    Prefill(epilogue, m, 0, n, c, ldc, accumulate);
    if (k == 0) return Finish(epilogue, m, 0, n, c, ldc);
  }
  if (n <= kSkinny) {
    // Column j of c is a times column j of b.
    for (Index j = 0; j < n; ++j) {
      const float* x = b.row_major ? b.data + j : b.data + j * b.stride;
      Gemv(m, k, a, x, b.row_major ? b.stride : 1, c + j * ldc, 1, workspace);
    }
    return Finish(epilogue, m, 0, n, c, ldc);
  }
  if (m <= kSkinny) {
    // Row i of c is b^T times row i of a.
    for (Index i = 0; i < m; ++i) {
      const float* x = a.row_major ? a.data + i * a.stride : a.data + i;
      Gemv(n, k, internal::Transposed(b), x, a.row_major ? 1 : a.stride, c + i, ldc, workspace);
    }
    return Finish(epilogue, m, 0, n, c, ldc);
  }
  constexpr int kRow = Eigen::RowMajor, kCol = Eigen::ColMajor;
  if (a.row_major && b.row_major)
    return Run<kRow, kRow>(m, n, k, a, b, c, ldc, accumulate, epilogue, workspace);
  if (a.row_major) return Run<kRow, kCol>(m, n, k, a, b, c, ldc, accumulate, epilogue, workspace);
  if (b.row_major) return Run<kCol, kRow>(m, n, k, a, b, c, ldc, accumulate, epilogue, workspace);
  Run<kCol, kCol>(m, n, k, a, b, c, ldc, accumulate, epilogue, workspace);
}

}  // namespace unthrottle::learner::eigen
