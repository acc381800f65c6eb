// The Eigen backend's allocation-free products against Eigen's own, for every storage order
// of operands and result, blocks with outer strides, accumulation, and shapes that make
// Eigen block the product (and so need the workspace's packing buffers).

#include <gtest/gtest.h>

#include <Eigen/Dense>

#include "learner/eigen/gemm.h"
#include "learner/eigen/gemm64.h"

namespace unthrottle::learner::eigen {
namespace {

using RowMajor = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

struct Shape {
  int m, n, k;
};

class GemmTest : public ::testing::TestWithParam<Shape> {};

template <class Expected, class Actual>
void ExpectClose(const Expected& expected, const Actual& actual, int depth) {
  ASSERT_EQ(actual.rows(), expected.rows());
  ASSERT_EQ(actual.cols(), expected.cols());
  // Sums of `depth` products of values in [-1, 1], accumulated in another order.
  const float tolerance = 1e-6f * static_cast<float>(depth);
  EXPECT_LE((expected - actual).cwiseAbs().maxCoeff(), tolerance);
}

TEST_P(GemmTest, MatchesEigenForEveryStorageOrder) {
  const auto [m, n, k] = GetParam();
  GemmWorkspace workspace;
  workspace.Reserve(static_cast<Eigen::Index>(std::max({m, n, k})) * std::max({m, n, k}));
  const Eigen::MatrixXf a = Eigen::MatrixXf::Random(m, k);
  const Eigen::MatrixXf b = Eigen::MatrixXf::Random(k, n);
  const RowMajor a_rows = a, b_rows = b;
  const Eigen::MatrixXf expected = a * b;

  Eigen::MatrixXf c(m, n);
  RowMajor c_rows(m, n);
  Gemm(a, b, c, /*accumulate=*/false, workspace);
  ExpectClose(expected, c, k);
  Gemm(a_rows, b, c, /*accumulate=*/false, workspace);
  ExpectClose(expected, c, k);
  Gemm(a, b_rows, c_rows, /*accumulate=*/false, workspace);
  ExpectClose(expected, c_rows, k);
  Gemm(a_rows, b_rows, c_rows, /*accumulate=*/false, workspace);
  ExpectClose(expected, c_rows, k);
  // Transposed views: (b^T a^T)^T = a b.
  Gemm(b.transpose(), a.transpose(), c_rows.transpose(), /*accumulate=*/false, workspace);
  ExpectClose(expected, c_rows, k);
}

TEST_P(GemmTest, AccumulatesIntoBlocksWithOuterStrides) {
  const auto [m, n, k] = GetParam();
  GemmWorkspace workspace;
  workspace.Reserve(static_cast<Eigen::Index>(std::max({m, n, k}) + 3) * (std::max({m, n, k}) + 3));
  const Eigen::MatrixXf a_big = Eigen::MatrixXf::Random(m + 3, k + 2);
  const RowMajor b_big = RowMajor::Random(k + 1, n + 2);
  Eigen::MatrixXf c_big = Eigen::MatrixXf::Random(m + 2, n + 1);
  const auto a = a_big.block(2, 1, m, k);
  const auto b = b_big.block(1, 2, k, n);
  const Eigen::MatrixXf expected = c_big.block(1, 0, m, n) + a * b;
  Gemm(a, b, c_big.block(1, 0, m, n), /*accumulate=*/true, workspace);
  ExpectClose(expected, c_big.block(1, 0, m, n), k + 1);
}

// Products with 64 result rows take the kernel of gemm64.h where Eigen's blocking allows; the
// backend's results are bit-identical to Eigen's only if every element is, for each storage
// order, accumulation, depth (below, at and past the depth loop's peel of 8) and column count
// (with and without a remainder of 4).
TEST(Gemm64Test, EqualsEigensProductBitForBit) {
  GemmWorkspace workspace;
  workspace.Reserve(300 * 300);
  for (const Eigen::Index k : {1, 2, 7, 8, 9, 64, 67, 259}) {
    for (const Eigen::Index n : {5, 8, 64, 101, 256}) {
#if defined(__AVX512F__)
      EXPECT_TRUE(Gemm64Applies(64, n, k)) << "64 x " << n << " x " << k;
#endif
      const Eigen::MatrixXf a = Eigen::MatrixXf::Random(64, k);
      const Eigen::MatrixXf b = Eigen::MatrixXf::Random(k, n);
      const RowMajor a_rows = a, b_rows = b;
      const Eigen::MatrixXf start = Eigen::MatrixXf::Random(64, n);
      Eigen::MatrixXf expected = start;
      expected.noalias() += a * b;
      Eigen::MatrixXf overwritten(64, n), accumulated = start;
      Gemm(a_rows, b, overwritten, /*accumulate=*/false, workspace);
      EXPECT_TRUE(overwritten == (a * b).eval()) << "64 x " << n << " x " << k;
      Gemm(a, b_rows, accumulated, /*accumulate=*/true, workspace);
      EXPECT_TRUE(accumulated == expected) << "64 x " << n << " x " << k;
    }
  }
}

TEST(GemmWorkspaceTest, RefusesAProductLargerThanReserved) {
  GemmWorkspace workspace;
  workspace.Reserve(16);
  const Eigen::MatrixXf a = Eigen::MatrixXf::Random(64, 64);
  Eigen::MatrixXf c(64, 64);
  EXPECT_THROW(Gemm(a, a, c, /*accumulate=*/false, workspace), std::logic_error);
}

TEST(GemmWorkspaceTest, RejectsShapesThatDoNotFit) {
  GemmWorkspace workspace;
  workspace.Reserve(64);
  const Eigen::MatrixXf a = Eigen::MatrixXf::Random(4, 3);
  Eigen::MatrixXf c(4, 4);
  EXPECT_THROW(Gemm(a, a, c, /*accumulate=*/false, workspace), std::logic_error);
}

INSTANTIATE_TEST_SUITE_P(Shapes, GemmTest,
                         ::testing::Values(Shape{1, 1, 1}, Shape{3, 5, 2}, Shape{1, 256, 64},
                                           Shape{64, 1, 64}, Shape{128, 256, 3},
                                           Shape{512, 256, 261}, Shape{2, 512, 256},
                                           Shape{300, 70, 500}),
                         [](const ::testing::TestParamInfo<Shape>& info) {
                           return std::to_string(info.param.m) + "x" +
                                  std::to_string(info.param.n) + "x" + std::to_string(info.param.k);
                         });

}  // namespace
}  // namespace unthrottle::learner::eigen
