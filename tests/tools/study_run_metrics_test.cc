#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "tools/study/paired_stats.h"
#include "tools/study/run_metrics.h"

namespace unthrottle::study {
namespace {

CurvePoint Point(uint64_t seed, const std::string& arm, int64_t step, double ret,
                 double sat_frac = 0) {
  CurvePoint point;
  point.seed = seed;
  point.arm = arm;
  point.step = step;
  point.ret = ret;
  point.reach_rate = ret > -200 ? 1 : 0;
  point.mean_abs_action = 0.5;
  point.sat_frac = sat_frac;
  point.p95_abs_action = 0.9;
  return point;
}

TEST(RunMetricsTest, FindsTheFirstEvaluationAtTheThreshold) {
  RunCurve run{1,
               "baseline",
               {Point(1, "baseline", 0, -200), Point(1, "baseline", 2500, -35),
                Point(1, "baseline", 5000, -30, 0.25)}};
  const RunMetrics m = ComputeRunMetrics(run, /*budget=*/5000);
  EXPECT_EQ(m.steps_to_threshold, 2500);  // -35 itself reaches it
  EXPECT_EQ(m.reached_threshold, 1);
  EXPECT_DOUBLE_EQ(m.auc, (-200 - 35 - 30) / 3.0);
  EXPECT_EQ(m.final_step, 5000);
  EXPECT_EQ(m.ret, -30);
  EXPECT_EQ(m.sat_frac, 0.25);
  EXPECT_EQ(m.reach_rate, 1);
}

TEST(RunMetricsTest, CensorsStepsToThresholdAtTheBudget) {
  RunCurve run{1, "gated", {Point(1, "gated", 2500, -60), Point(1, "gated", 5000, -35.01)}};
  const RunMetrics m = ComputeRunMetrics(run, /*budget=*/40000);
  EXPECT_EQ(m.steps_to_threshold, 40000);
  EXPECT_EQ(m.reached_threshold, 0);
  EXPECT_THROW(ComputeRunMetrics(RunCurve{1, "gated", {}}, 40000), std::invalid_argument);
  EXPECT_THROW(ComputeRunMetrics(run, 0), std::invalid_argument);
}

TEST(RunMetricsTest, CensoredRunsEnterThePairedComparisonAtTheBudget) {
  // The baseline reaches the threshold at 10000, 15000 and 20000; the bypass never does, so
  // its steps are the budget: d = (30000, 25000, 20000), t = 25000 / (5000 / sqrt(3)).
  std::vector<double> base, bypass;
  for (int k = 0; k < 3; ++k) {
    const int64_t reach = 10000 + 5000 * k;
    base.push_back(
        ComputeRunMetrics(
            {static_cast<uint64_t>(k), "baseline", {Point(k, "baseline", reach, -33)}}, 40000)
            .steps_to_threshold);
    bypass.push_back(
        ComputeRunMetrics({static_cast<uint64_t>(k), "gated", {Point(k, "gated", reach, -50)}},
                          40000)
            .steps_to_threshold);
  }
  const PairedComparison c = ComparePaired(base, bypass, Better::kLower);
  EXPECT_DOUBLE_EQ(c.bypass_mean, 40000);
  EXPECT_DOUBLE_EQ(c.mean_diff, 25000);
  EXPECT_NEAR(c.t, 25000 / (5000 / std::sqrt(3.0)), 1e-9);
  EXPECT_EQ(c.verdict, Verdict::kBypassLoses);
}

TEST(RunMetricsTest, GroupsRunsAndKeepsTheLaterRowOfARepeatedStep) {
  const std::vector<CurvePoint> points = {
      Point(2, "gated", 5000, -50),
      Point(1, "gated", 0, -200),
      Point(1, "baseline", 5000, -40),
      Point(1, "gated", 5000, -60),
      Point(1, "baseline", 0, -190),
      Point(1, "gated", 5000, -45)};  // the final evaluation, written after the periodic one
  const std::vector<RunCurve> runs = GroupRuns(points);
  ASSERT_EQ(runs.size(), 3u);
  EXPECT_EQ(runs[0].arm, "baseline");
  EXPECT_EQ(runs[1].arm, "gated");
  EXPECT_EQ(runs[1].seed, 1u);
  EXPECT_EQ(runs[2].seed, 2u);
  ASSERT_EQ(runs[0].points.size(), 2u);
  EXPECT_EQ(runs[0].points[0].step, 0);  // sorted by step
  ASSERT_EQ(runs[1].points.size(), 2u);
  EXPECT_EQ(runs[1].points[1].ret, -45);
}

}  // namespace
}  // namespace unthrottle::study
