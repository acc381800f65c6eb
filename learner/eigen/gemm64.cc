#include "learner/eigen/gemm64.h"

#include <Eigen/Core>
#include <stdexcept>

#if defined(__AVX512F__)
#include <immintrin.h>
#endif

namespace unthrottle::learner::eigen {

using Eigen::Index;

#if defined(__AVX512F__)

namespace {

constexpr Index kRows = 64;
// Eigen's gebp: 16 floats a packet, its depth loop peeled by 8.
constexpr Index kPacket = 16, kPeel = 8;

// s_q += a b(l, q) for the 4 row packets of column group q, rows [48, 64) into `last`.
struct Columns4 {
  __m512 head[3][4];  // rows [0, 48): one chain each
  __m512 even[4];     // rows [48, 64): even l below k & ~7, then the tail
  __m512 odd[4];      // rows [48, 64): odd l below k & ~7
};

inline void Step4(const float* a_column, const float* b_l, Index b_col, __m512 (&head)[3][4],
                  __m512 (&last)[4]) {
  const __m512 a0 = _mm512_loadu_ps(a_column);
  const __m512 a1 = _mm512_loadu_ps(a_column + kPacket);
  const __m512 a2 = _mm512_loadu_ps(a_column + 2 * kPacket);
  const __m512 a3 = _mm512_loadu_ps(a_column + 3 * kPacket);
  for (int q = 0; q < 4; ++q) {
    const __m512 b = _mm512_set1_ps(b_l[q * b_col]);
    head[0][q] = _mm512_fmadd_ps(a0, b, head[0][q]);
    head[1][q] = _mm512_fmadd_ps(a1, b, head[1][q]);
    head[2][q] = _mm512_fmadd_ps(a2, b, head[2][q]);
    last[q] = _mm512_fmadd_ps(a3, b, last[q]);
  }
}

// Column j of the result from its four row packets' sums, through the epilogue.
inline void StoreColumn(const __m512 (&sums)[4], Index j, float* c_j, bool accumulate,
                        const GemmEpilogue& epilogue) {
  const __m512 zero = _mm512_setzero_ps();
  const float* gate = epilogue.gate == nullptr
                          ? nullptr
                          : epilogue.gate + (j % epilogue.gate_period) * epilogue.gate_stride;
  for (int p = 0; p < 4; ++p) {
    const __m512 base = epilogue.bias != nullptr ? _mm512_loadu_ps(epilogue.bias + p * kPacket)
                        : accumulate             ? _mm512_loadu_ps(c_j + p * kPacket)
                                                 : zero;
    __m512 x = _mm512_add_ps(sums[p], base);
    if (epilogue.relu) x = _mm512_max_ps(x, zero);
    if (gate != nullptr) {
      const __m512 g = _mm512_loadu_ps(gate + p * kPacket);
      x = _mm512_maskz_mov_ps(_mm512_cmp_ps_mask(g, zero, _CMP_GT_OQ), x);
    }
    _mm512_storeu_ps(c_j + p * kPacket, x);
  }
}

}  // namespace

bool Gemm64Applies(Index m, Index n, Index k) {
  if (m != kRows || n < 1 || k < 1) return false;
  Index kc = k, mc = m, nc = n;
  Eigen::internal::computeProductBlockingSizes<float, float, 1>(kc, mc, nc, Index{1});
  // mc = 48 makes gebp calls of 48 and 16 rows; mc >= 64 one call that splits 48 + 16.
  return kc == k && (mc == 48 || mc >= kRows);
}

void Gemm64(Index first, Index n, Index k, const float* a, Index a_stride, bool a_row_major,
            const float* b, Index b_row, Index b_col, float* c, Index ldc, bool accumulate,
            const GemmEpilogue& epilogue, float* packed) {
  if (a_row_major) {
    for (Index l = 0; l < k; ++l)
      for (Index i = 0; i < kRows; ++i) packed[l * kRows + i] = a[i * a_stride + l];
    a = packed;
    a_stride = kRows;
  }
  const Index peeled = k & ~(kPeel - 1);
  const Index end = first + n;
  Index j = first;
  for (; j + 4 <= end; j += 4) {
    Columns4 s;
    for (int q = 0; q < 4; ++q) {
      for (auto& head : s.head) head[q] = _mm512_setzero_ps();
      s.even[q] = _mm512_setzero_ps();
      s.odd[q] = _mm512_setzero_ps();
    }
    const float* b_j = b + j * b_col;
    Index l = 0;
    for (; l < peeled; l += 2) {
      Step4(a + l * a_stride, b_j + l * b_row, b_col, s.head, s.even);
      Step4(a + (l + 1) * a_stride, b_j + (l + 1) * b_row, b_col, s.head, s.odd);
    }
    for (int q = 0; q < 4; ++q) s.even[q] = _mm512_add_ps(s.even[q], s.odd[q]);
    for (; l < k; ++l) Step4(a + l * a_stride, b_j + l * b_row, b_col, s.head, s.even);
    for (int q = 0; q < 4; ++q) {
      const __m512 sums[4] = {s.head[0][q], s.head[1][q], s.head[2][q], s.even[q]};
      StoreColumn(sums, j + q, c + (j + q) * ldc, accumulate, epilogue);
    }
  }
  // The last n mod 4 columns: one chain per element.
  for (; j < end; ++j) {
    __m512 s[4];
    for (__m512& sum : s) sum = _mm512_setzero_ps();
    const float* b_j = b + j * b_col;
    for (Index l = 0; l < k; ++l) {
      const __m512 b_lj = _mm512_set1_ps(b_j[l * b_row]);
      for (int p = 0; p < 4; ++p)
        s[p] = _mm512_fmadd_ps(_mm512_loadu_ps(a + l * a_stride + p * kPacket), b_lj, s[p]);
    }
    StoreColumn(s, j, c + j * ldc, accumulate, epilogue);
  }
}

#else  // !__AVX512F__: Eigen's kernels have other register blocks; callers use Eigen.

bool Gemm64Applies(Index, Index, Index) { return false; }

void Gemm64(Index, Index, Index, const float*, Index, bool, const float*, Index, Index, float*,
            Index, bool, const GemmEpilogue&, float*) {
  throw std::logic_error("Gemm64: this build has no AVX-512");
}

#endif

}  // namespace unthrottle::learner::eigen
