#pragma once
// Products with exactly 64 result rows (every product of the 64-wide toy networks) without
// Eigen's packing and blocking, with the same floating-point operations per result element as
// Eigen's gebp kernel on this build, so that swapping one for the other changes no bit.
//
// Eigen 3.4 with AVX-512 (16 floats a packet, 48 x 4 register blocks) blocks a 64-row product
// into rows [0, 48) and [48, 64) (mc = 48, or mc >= 64 with the same split inside gebp) and,
// when the whole depth is one block (kc = k), computes element (i, j) as
//   rows [0, 48), and every row of the last n mod 4 columns: s = 0; s = fma(a_il, b_lj, s)
//     for l = 0, 1, ..., k - 1;
//   rows [48, 64) of the other columns: the same chain over the even l < k8 = k & ~7 in one
//     sum and over the odd l < k8 in another, the two added, then l = k8, ..., k - 1 chained on;
// and stores s + c (c: the old result, or 0). This unit does exactly that and nothing else:
// Gemm64Applies says when Eigen's blocking is that one, and callers use Eigen otherwise.
//
// Cost: 16 fused multiply-adds per 8 loads in a 64 x 4 register block, the epilogue applied in
// registers, and no copy of the right operand; a row-major left operand (a weight matrix in the
// forward pass) is first transposed into `packed` (64 k floats).

#include <Eigen/Core>

#include "learner/eigen/gemm.h"

namespace unthrottle::learner::eigen {

// Whether this build has the kernel (AVX-512) and Eigen would block the m x n x k product as
// described above.
bool Gemm64Applies(Eigen::Index m, Eigen::Index n, Eigen::Index k);

// Columns [first, first + n) of c (64 rows, column-major, column stride ldc) = a (64 x k)
// b (k x n) + (the old c when `accumulate`, else 0), through `epilogue` (gemm.h). a(i, l) at
// a[i + l * a_stride] (column-major) when !a_row_major, else at a[i * a_stride + l] and copied
// to `packed` (64 k floats) first; b(l, j) at b[l * b_row + j * b_col]. Only when
// Gemm64Applies(64, total_n, k) for the whole product of total_n columns whose columns these
// are (`first` a multiple of 4); then every element is the one Eigen's gebp gives.
void Gemm64(Eigen::Index first, Eigen::Index n, Eigen::Index k, const float* a,
            Eigen::Index a_stride, bool a_row_major, const float* b, Eigen::Index b_row,
            Eigen::Index b_col, float* c, Eigen::Index ldc, bool accumulate,
            const GemmEpilogue& epilogue, float* packed);

}  // namespace unthrottle::learner::eigen
