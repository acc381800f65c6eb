#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <stdexcept>

#include "study_test_dir.h"
#include "tools/study/curves.h"

namespace unthrottle::study {
namespace {

std::vector<CurvePoint> Parse(const std::string& text) {
  std::istringstream in(text);
  return ParseCurves(in, "curves.csv");
}

std::string ErrorOf(const std::string& text) {
  try {
    Parse(text);
  } catch (const std::runtime_error& error) {
    return error.what();
  }
  return "";
}

TEST(CurvesTest, RoundTripsEveryValueExactly) {
  TestDir dir;
  CurvePoint point;
  point.seed = 18446744073709551615ull;
  point.arm = "ungated";
  point.step = 40000;
  point.ret = -30.272727272727273;
  point.reach_rate = 1.0 / 3;
  point.mean_abs_action = 0.1;
  point.sat_frac = 0;
  point.p95_abs_action = 0.99999994;
  const auto path = dir.path() / "curves.csv";
  WriteCurves(path, {point, point});
  std::ifstream in(path);
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header, kCurvesHeader);
  const std::vector<CurvePoint> read = ReadCurves(path);
  ASSERT_EQ(read.size(), 2u);
  EXPECT_EQ(read[1].seed, point.seed);
  EXPECT_EQ(read[1].arm, point.arm);
  EXPECT_EQ(read[1].step, point.step);
  EXPECT_EQ(read[1].ret, point.ret);
  EXPECT_EQ(read[1].reach_rate, point.reach_rate);
  EXPECT_EQ(read[1].mean_abs_action, point.mean_abs_action);
  EXPECT_EQ(read[1].sat_frac, point.sat_frac);
  EXPECT_EQ(read[1].p95_abs_action, point.p95_abs_action);
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "curves.csv.tmp"));
}

TEST(CurvesTest, AcceptsBlanksAroundFieldsAndBlankLines) {
  const auto points = Parse(
      "seed, arm, step, return, reach_rate, mean_abs_action, sat_frac, p95_abs_action\r\n"
      "\n"
      " 3 , gated , 2500 , -41.5 , 0.5 , 0.7 , 0.25 , 0.95\r\n");
  ASSERT_EQ(points.size(), 1u);
  EXPECT_EQ(points[0].seed, 3u);
  EXPECT_EQ(points[0].arm, "gated");
  EXPECT_EQ(points[0].step, 2500);
  EXPECT_EQ(points[0].ret, -41.5);
  EXPECT_EQ(points[0].p95_abs_action, 0.95);
}

TEST(CurvesTest, RejectsMalformedInputNamingLineAndColumn) {
  const std::string header = std::string(kCurvesHeader) + "\n";
  EXPECT_NE(ErrorOf("seed,arm,step,return\n").find("curves.csv:1: expected the header"),
            std::string::npos);
  EXPECT_NE(ErrorOf("").find("curves.csv: empty"), std::string::npos);
  EXPECT_NE(ErrorOf(header + "1,baseline,0,-200,0,0,0,0\n1,baseline,x,-200,0,0,0,0\n")
                .find("curves.csv:3: column 'step': not a number: 'x'"),
            std::string::npos);
  EXPECT_NE(ErrorOf(header + "1,baseline,0,-200,0,0,0\n").find("curves.csv:2: expected 8 fields"),
            std::string::npos);
  EXPECT_NE(ErrorOf(header + "1,baseline,0,-200,0,0,0,0,\n").find("expected 8 fields, got 9"),
            std::string::npos);
  EXPECT_NE(ErrorOf(header + "1,baseline,0,nan,0,0,0,0\n").find("column 'return': not finite"),
            std::string::npos);
  EXPECT_NE(ErrorOf(header + "1,,0,-200,0,0,0,0\n").find("column 'arm': empty"), std::string::npos);
  EXPECT_NE(ErrorOf(header + "-1,baseline,0,-200,0,0,0,0\n").find("column 'seed'"),
            std::string::npos);
  EXPECT_THROW(ReadCurves("/nonexistent/curves.csv"), std::runtime_error);
}

TEST(CurvesTest, RejectsArmNamesThatWouldBreakTheCsv) {
  TestDir dir;
  CurvePoint point;
  point.arm = "a,b";
  EXPECT_THROW(WriteCurves(dir.path() / "curves.csv", {point}), std::invalid_argument);
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "curves.csv"));
}

TEST(CurvesTest, TakesTheMetricsOfAnEvaluationResult) {
  msg::EvalResult eval;
  eval.set_env_step(2500);
  auto& metrics = *eval.mutable_metrics();
  metrics["return"] = -40;
  metrics["reach_rate"] = 0.75;
  metrics["mean_abs_action"] = 0.6;
  metrics["sat_frac"] = 0.2;
  const auto missing = [&] { CurvePointFromEval(4, "gated", eval); };
  EXPECT_THROW(missing(), std::invalid_argument);
  metrics["p95_abs_action"] = 0.97;
  const CurvePoint point = CurvePointFromEval(4, "gated", eval);
  EXPECT_EQ(point.seed, 4u);
  EXPECT_EQ(point.arm, "gated");
  EXPECT_EQ(point.step, 2500);
  EXPECT_EQ(point.ret, -40);
  EXPECT_EQ(point.reach_rate, 0.75);
  EXPECT_EQ(point.p95_abs_action, 0.97);
}

}  // namespace
}  // namespace unthrottle::study
