#include "tools/study/study_spec.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "study_test_dir.h"

namespace unthrottle::study {
namespace {

CurvePoint Point(const std::string& arm, int64_t step) {
  CurvePoint point;
  point.seed = 1;
  point.arm = arm;
  point.step = step;
  return point;
}

std::string ErrorOf(const StudySpec& spec, const std::vector<CurvePoint>& curves) {
  try {
    PlanStudy(spec, curves, "curves.csv");
  } catch (const std::runtime_error& error) {
    return error.what();
  }
  return "";
}

TEST(StudySpecTest, DefaultsComeFromTheCurves) {
  const StudyPlan plan = PlanStudy(
      StudySpec(),
      {Point("ungated", 2000), Point("baseline", 0), Point("zeta", 3000), Point("gated", 1000)},
      "curves.csv");
  EXPECT_EQ(plan.budget, 3000);
  EXPECT_EQ(plan.return_threshold, -35);
  EXPECT_EQ(plan.bypass_arms, (std::vector<std::string>{"gated", "ungated", "zeta"}));
}

TEST(StudySpecTest, SavedSpecLoadsBack) {
  TestDir dir;
  StudySpec spec;
  spec.set_budget(40000);
  spec.set_return_threshold(-40);
  spec.add_bypass_arms("ungated");
  SaveStudySpec(dir.path() / kStudySpecFile, spec);
  const StudySpec loaded = LoadStudySpec(dir.path() / kStudySpecFile);
  EXPECT_EQ(loaded.budget(), 40000);
  EXPECT_EQ(loaded.return_threshold(), -40);
  ASSERT_EQ(loaded.bypass_arms_size(), 1);
  const StudyPlan plan =
      PlanStudy(loaded, {Point("baseline", 100), Point("gated", 100), Point("ungated", 100)}, "c");
  EXPECT_EQ(plan.budget, 40000);
  EXPECT_EQ(plan.bypass_arms, (std::vector<std::string>{"ungated"}));
}

TEST(StudySpecTest, ParseErrorsNameTheLine) {
  TestDir dir;
  const auto path = dir.Write(kStudySpecFile, "budget: 40000\nbudgte: 3\n");
  try {
    LoadStudySpec(path);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find(path.string() + ":2:"), std::string::npos)
        << error.what();
  }
  EXPECT_THROW(LoadStudySpec(dir.path() / "missing.txtpb"), std::runtime_error);
}

TEST(StudySpecTest, RejectsInconsistentStudies) {
  const std::vector<CurvePoint> curves = {Point("baseline", 1000), Point("gated", 2000)};
  StudySpec short_budget;
  short_budget.set_budget(1500);
  EXPECT_NE(ErrorOf(short_budget, curves).find("step 2000, past the budget 1500"),
            std::string::npos);
  StudySpec unknown_arm;
  unknown_arm.add_bypass_arms("ungated");
  EXPECT_NE(ErrorOf(unknown_arm, curves).find("'ungated' has no runs"), std::string::npos);
  StudySpec baseline_as_bypass;
  baseline_as_bypass.add_bypass_arms("baseline");
  EXPECT_NE(ErrorOf(baseline_as_bypass, curves).find("baseline arm itself"), std::string::npos);
  EXPECT_NE(ErrorOf(StudySpec(), {Point("gated", 1000)}).find("no runs of the arm 'baseline'"),
            std::string::npos);
  EXPECT_NE(ErrorOf(StudySpec(), {}).find("no evaluations"), std::string::npos);
  StudySpec no_threshold;
  no_threshold.set_return_threshold(std::nan(""));
  EXPECT_NE(ErrorOf(no_threshold, curves).find("return_threshold"), std::string::npos);
}

}  // namespace
}  // namespace unthrottle::study
