// The stats a learner publishes: means over the updates since the last publication.

#include "learner/diagnostics.h"

#include <gtest/gtest.h>

#include <cmath>

namespace unthrottle::learner {
namespace {

UpdateDiagnostics Report(double alpha, bool bypass, int64_t masked, double w_mean) {
  UpdateDiagnostics report;
  report.alpha = alpha;
  report.actor_loss = 2 * alpha;
  report.critic_loss = 3 * alpha;
  report.alpha_loss = -alpha;
  report.bypass = bypass;
  report.bypass_grad_ratio = bypass ? 4 * alpha : 0;
  DimDiagnostics dim;
  dim.sat_frac = 0.5;
  dim.mask_frac = masked / 10.0;
  dim.masked = masked;
  dim.w_mean = w_mean;
  dim.w_abs = std::abs(w_mean);
  dim.into_wall_frac = masked > 0 ? 1.0 : 0.0;
  report.dims = {dim};
  return report;
}

TEST(DiagnosticsAggregator, AveragesOverUpdatesAndPoolsMaskedEntries) {
  DiagnosticsAggregator aggregator;
  aggregator.Add(Report(1.0, true, /*masked=*/1, /*w_mean=*/4.0));
  aggregator.Add(Report(3.0, true, /*masked=*/3, /*w_mean=*/-4.0));
  aggregator.Add(Report(2.0, true, /*masked=*/0, /*w_mean=*/0.0));
  google::protobuf::Map<std::string, double> values;
  aggregator.Flush(values);
  EXPECT_DOUBLE_EQ(values["alpha"], 2.0);
  EXPECT_DOUBLE_EQ(values["actor_loss"], 4.0);
  EXPECT_DOUBLE_EQ(values["critic_loss"], 6.0);
  EXPECT_DOUBLE_EQ(values["alpha_loss"], -2.0);
  EXPECT_DOUBLE_EQ(values["bypass_grad_ratio"], 8.0);
  EXPECT_DOUBLE_EQ(values["mask_frac/0"], 4.0 / 30.0);
  EXPECT_DOUBLE_EQ(values["w_mean/0"], (4.0 - 12.0) / 4.0);  // pooled, not a mean of means
  EXPECT_DOUBLE_EQ(values["w_abs/0"], 4.0);
  EXPECT_DOUBLE_EQ(values["into_wall_frac/0"], 1.0);
  EXPECT_DOUBLE_EQ(values["sat_frac/0"], 0.5);
  EXPECT_EQ(aggregator.count(), 0);
}

TEST(DiagnosticsAggregator, BaselineReportsOnlyTheSacValues) {
  DiagnosticsAggregator aggregator;
  aggregator.Add(Report(1.0, false, 0, 0));
  google::protobuf::Map<std::string, double> values;
  aggregator.Flush(values);
  EXPECT_EQ(values.count("alpha"), 1u);
  EXPECT_EQ(values.count("sat_frac/0"), 1u);
  EXPECT_EQ(values.count("bypass_grad_ratio"), 0u);
  EXPECT_EQ(values.count("mask_frac/0"), 0u);
  EXPECT_EQ(values.count("w_mean/0"), 0u);
}

TEST(DiagnosticsAggregator, LeavesOutMeansOverNoMaskedEntryAndWritesNothingWhenEmpty) {
  DiagnosticsAggregator aggregator;
  google::protobuf::Map<std::string, double> values;
  aggregator.Flush(values);
  EXPECT_TRUE(values.empty());
  aggregator.Add(Report(1.0, true, 0, 0));
  aggregator.Flush(values);
  EXPECT_DOUBLE_EQ(values["mask_frac/0"], 0.0);
  EXPECT_EQ(values.count("w_mean/0"), 0u);
  EXPECT_EQ(values.count("into_wall_frac/0"), 0u);
}

}  // namespace
}  // namespace unthrottle::learner
