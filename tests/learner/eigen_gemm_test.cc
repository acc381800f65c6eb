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

// The epilogue stores what the product followed by its passes would: a bias in place of the
// old result, then the ReLU, then the ReLU's backward through activations whose columns
// repeat with period `gate_period` - bit for bit, on the 64-row kernel, Eigen's path and the
// matrix-vector path.
TEST(GemmEpilogueTest, EqualsTheProductFollowedByItsPasses) {
  GemmWorkspace workspace;
  workspace.Reserve(300 * 300);
  for (const Shape shape : {Shape{64, 96, 64}, Shape{96, 40, 9}, Shape{64, 3, 64}}) {
    const auto [m, n, k] = shape;
    const RowMajor weight = RowMajor::Random(m, k);
    const Eigen::MatrixXf in = Eigen::MatrixXf::Random(k, n);
    const Eigen::VectorXf bias = Eigen::VectorXf::Random(m);
    const Eigen::MatrixXf activation = Eigen::MatrixXf::Random(m + 5, n / 2 + 1);
    const auto gate = activation.block(2, 0, m, n / 2 + n % 2);
    const std::string name =
        std::to_string(m) + " x " + std::to_string(n) + " x " + std::to_string(k);

    Eigen::MatrixXf expected(m, n);
    expected.colwise() = bias;
    Gemm(weight, in, expected, /*accumulate=*/true, workspace);
    expected = expected.cwiseMax(0.0f);
    GemmEpilogue affine_relu;
    affine_relu.bias = bias.data();
    affine_relu.relu = true;
    Eigen::MatrixXf actual(m, n);
    Gemm(weight, in, actual, /*accumulate=*/false, workspace, affine_relu);
    EXPECT_TRUE(actual == expected) << name;

    Gemm(weight, in, expected, /*accumulate=*/false, workspace);
    for (Eigen::Index j = 0; j < n; ++j)
      for (Eigen::Index i = 0; i < m; ++i)
        if (!(gate(i, j % gate.cols()) > 0)) expected(i, j) = 0;
    GemmEpilogue through_relu;
    through_relu.gate = gate.data();
    through_relu.gate_stride = gate.outerStride();
    through_relu.gate_period = gate.cols();
    Gemm(weight, in, actual, /*accumulate=*/false, workspace, through_relu);
    EXPECT_TRUE(actual == expected) << name;
  }
}

TEST(GemmEpilogueTest, RefusesABiasWithAccumulationAndARowMajorResult) {
  GemmWorkspace workspace;
  workspace.Reserve(64 * 64);
  const Eigen::MatrixXf a = Eigen::MatrixXf::Random(64, 64);
  const Eigen::VectorXf bias = Eigen::VectorXf::Zero(64);
  GemmEpilogue epilogue;
  epilogue.bias = bias.data();
  Eigen::MatrixXf c(64, 64);
  RowMajor c_rows(64, 64);
  EXPECT_THROW(Gemm(a, a, c, /*accumulate=*/true, workspace, epilogue), std::logic_error);
  EXPECT_THROW(Gemm(a, a, c_rows, /*accumulate=*/false, workspace, epilogue), std::logic_error);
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
