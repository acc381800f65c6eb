#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "tools/study/paired_stats.h"

namespace unthrottle::study {
namespace {

TEST(PairedStatsTest, ComputesTheHandWorkedExample) {
  // d = (3, 2, 4): mean 3, sample sd 1, t = 3 / (1 / sqrt(3)) = 5.196.
  const PairedComparison c = ComparePaired({10, 12, 14}, {13, 14, 18}, Better::kHigher);
  EXPECT_EQ(c.n, 3);
  EXPECT_DOUBLE_EQ(c.baseline_mean, 12);
  EXPECT_DOUBLE_EQ(c.bypass_mean, 15);
  EXPECT_DOUBLE_EQ(c.mean_diff, 3);
  EXPECT_DOUBLE_EQ(c.sd_diff, 1);
  EXPECT_NEAR(c.t, 3 * std::sqrt(3.0), 1e-12);
  EXPECT_EQ(c.verdict, Verdict::kBypassWins);
}

TEST(PairedStatsTest, VerdictFollowsWhichSideIsBetter) {
  const std::vector<double> base = {10, 12, 14}, higher = {13, 14, 18}, lower = {7, 10, 10};
  EXPECT_EQ(ComparePaired(base, higher, Better::kHigher).verdict, Verdict::kBypassWins);
  EXPECT_EQ(ComparePaired(base, lower, Better::kHigher).verdict, Verdict::kBypassLoses);
  EXPECT_EQ(ComparePaired(base, higher, Better::kLower).verdict, Verdict::kBypassLoses);
  EXPECT_EQ(ComparePaired(base, lower, Better::kLower).verdict, Verdict::kBypassWins);
  EXPECT_EQ(ComparePaired(base, higher, Better::kNeither).verdict, Verdict::kBypassHigher);
  EXPECT_EQ(ComparePaired(base, lower, Better::kNeither).verdict, Verdict::kBypassLower);
  EXPECT_EQ(VerdictText(Verdict::kBypassLoses), "bypass loses");
  EXPECT_EQ(VerdictText(Verdict::kBypassHigher), "bypass higher");
}

TEST(PairedStatsTest, SmallTIsNoEffect) {
  // d = (1, -1, 2): mean 2/3, sd sqrt(7/3), t = 0.756.
  const PairedComparison c = ComparePaired({0, 0, 0}, {1, -1, 2}, Better::kHigher);
  EXPECT_NEAR(c.sd_diff, std::sqrt(7.0 / 3), 1e-12);
  EXPECT_NEAR(c.t, (2.0 / 3) / (std::sqrt(7.0 / 3) / std::sqrt(3.0)), 1e-12);
  EXPECT_EQ(c.verdict, Verdict::kNoEffect);
  // Just past and just short of |t| = 2: d = (1 + e, 1 - e) has t = 1 / e.
  EXPECT_EQ(ComparePaired({0, 0}, {1.49, 0.51}, Better::kHigher).verdict, Verdict::kBypassWins);
  EXPECT_EQ(ComparePaired({0, 0}, {1.51, 0.49}, Better::kHigher).verdict, Verdict::kNoEffect);
}

TEST(PairedStatsTest, ZeroSpreadIsCertainUnlessThereIsNoDifference) {
  const PairedComparison same = ComparePaired({1, 2, 3}, {1, 2, 3}, Better::kHigher);
  EXPECT_EQ(same.t, 0);
  EXPECT_EQ(same.verdict, Verdict::kNoEffect);
  const PairedComparison shifted = ComparePaired({1, 2, 3}, {0, 1, 2}, Better::kHigher);
  EXPECT_EQ(shifted.sd_diff, 0);
  EXPECT_TRUE(std::isinf(shifted.t) && shifted.t < 0);
  EXPECT_EQ(shifted.verdict, Verdict::kBypassLoses);
  // 0.25 - 0.5, 0.3 - 0.55 and 0.2 - 0.45 are -0.25 only up to rounding.
  const PairedComparison rounded =
      ComparePaired({0.5, 0.55, 0.45}, {0.25, 0.3, 0.2}, Better::kNeither);
  EXPECT_EQ(rounded.sd_diff, 0);
  EXPECT_TRUE(std::isinf(rounded.t) && rounded.t < 0);
  EXPECT_EQ(rounded.verdict, Verdict::kBypassLower);
}

TEST(PairedStatsTest, OnePairHasNoT) {
  const PairedComparison c = ComparePaired({1}, {5}, Better::kHigher);
  EXPECT_DOUBLE_EQ(c.mean_diff, 4);
  EXPECT_TRUE(std::isnan(c.t));
  EXPECT_EQ(c.verdict, Verdict::kNoEffect);
}

TEST(PairedStatsTest, RejectsUnpairedInput) {
  EXPECT_THROW(ComparePaired({1, 2}, {1}, Better::kHigher), std::invalid_argument);
  EXPECT_THROW(ComparePaired({}, {}, Better::kHigher), std::invalid_argument);
}

}  // namespace
}  // namespace unthrottle::study
