#include "learner/eigen/gemm.h"

#include <Eigen/Dense>
#include <algorithm>

namespace unthrottle::learner::eigen {
namespace {

using Eigen::Index;

// Eigen's blocking for one product (the sizes its product expressions would choose), with
// the packed blocks placed in the workspace instead of on the heap or the stack.
class WorkspaceBlocking : public Eigen::internal::level3_blocking<float, float> {
 public:
  WorkspaceBlocking(Index m, Index n, Index k, GemmWorkspace& workspace) {
    m_mc = m;
    m_nc = n;
    m_kc = k;
    Eigen::internal::computeProductBlockingSizes<float, float, 1>(m_kc, m_mc, m_nc,
                                                                  /*num_threads=*/1);
    // The blocks never exceed the operands: kc <= k, mc <= m, nc <= n.
    if (m_kc * m_mc > workspace.capacity() || m_kc * m_nc > workspace.capacity())
      throw std::logic_error("Gemm: product larger than its workspace was reserved for");
    m_blockA = workspace.packed_lhs();
    m_blockB = workspace.packed_rhs();
  }
};

template <int LhsOrder, int RhsOrder>
void Run(Index m, Index n, Index k, GemmOperand a, GemmOperand b, float* c, Index ldc,
         GemmWorkspace& workspace) {
  WorkspaceBlocking blocking(m, n, k, workspace);
  Eigen::internal::general_matrix_matrix_product<Index, float, LhsOrder, false, float, RhsOrder,
                                                 false, Eigen::ColMajor, 1>::run(m, n, k, a.data,
                                                                                 a.stride, b.data,
                                                                                 b.stride, c, 1,
                                                                                 ldc, 1.0f,
                                                                                 blocking);
}

}  // namespace

void GemmWorkspace::Reserve(Index floats) {
  if (floats <= capacity()) return;
  packed_lhs_.resize(floats);
  packed_rhs_.resize(floats);
}

void GemmColumnMajor(Index m, Index n, Index k, GemmOperand a, GemmOperand b, float* c,
                     Index ldc, bool accumulate, GemmWorkspace& workspace) {
  if (m == 0 || n == 0) return;
  if (!accumulate)
    for (Index j = 0; j < n; ++j) std::fill_n(c + j * ldc, m, 0.0f);
  if (k == 0) return;
  constexpr int kRow = Eigen::RowMajor, kCol = Eigen::ColMajor;
  if (a.row_major && b.row_major) return Run<kRow, kRow>(m, n, k, a, b, c, ldc, workspace);
  if (a.row_major) return Run<kRow, kCol>(m, n, k, a, b, c, ldc, workspace);
  if (b.row_major) return Run<kCol, kRow>(m, n, k, a, b, c, ldc, workspace);
  Run<kCol, kCol>(m, n, k, a, b, c, ldc, workspace);
}

}  // namespace unthrottle::learner::eigen
