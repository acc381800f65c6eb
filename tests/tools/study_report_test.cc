#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "study_test_dir.h"
#include "tools/study/calibration.h"
#include "tools/study/report.h"

namespace unthrottle::study {
namespace {

// Three seeds, evaluated at 0, 1000 and 2000 steps (the budget). The baseline reaches the
// threshold (-35); gated ends far worse; ungated saturates (sat_frac near 1).
constexpr char kCurves[] =
    "seed,arm,step,return,reach_rate,mean_abs_action,sat_frac,p95_abs_action\n"
    "1,baseline,0,-200,0,0.1,0,0.2\n"
    "1,baseline,1000,-40,1,0.6,0.3,0.95\n"
    "1,baseline,2000,-31,1,0.7,0.5,0.97\n"
    "2,baseline,0,-200,0,0.1,0,0.2\n"
    "2,baseline,1000,-34,1,0.6,0.35,0.96\n"
    "2,baseline,2000,-30,1,0.7,0.55,0.98\n"
    "3,baseline,0,-190,0.05,0.1,0,0.2\n"
    "3,baseline,1000,-45,1,0.6,0.25,0.95\n"
    "3,baseline,2000,-32,1,0.7,0.45,0.97\n"
    "1,gated,0,-200,0,0.1,0,0.2\n"
    "1,gated,1000,-60,1,0.5,0.2,0.92\n"
    "1,gated,2000,-50,1,0.5,0.25,0.93\n"
    "2,gated,0,-200,0,0.1,0,0.2\n"
    "2,gated,1000,-70,0.9,0.5,0.2,0.92\n"
    "2,gated,2000,-55,1,0.5,0.3,0.93\n"
    "3,gated,0,-195,0,0.1,0,0.2\n"
    "3,gated,1000,-80,0.8,0.5,0.2,0.92\n"
    "3,gated,2000,-52,1,0.5,0.2,0.93\n"
    "1,ungated,0,-200,0,0.1,0,0.2\n"
    "1,ungated,1000,-150,0.3,0.99,0.97,1\n"
    "1,ungated,2000,-180,0.1,1,0.99,1\n"
    "2,ungated,0,-200,0,0.1,0,0.2\n"
    "2,ungated,1000,-160,0.2,0.99,0.98,1\n"
    "2,ungated,2000,-190,0.05,1,1,1\n"
    "3,ungated,0,-190,0.05,0.1,0,0.2\n"
    "3,ungated,1000,-140,0.3,0.99,0.96,1\n";  // seed 3 stopped early

// The first line of `text` that starts with `start`, with runs of blanks squeezed to one.
std::string Line(const std::string& text, const std::string& start) {
  auto at = text.find("\n" + start);
  if (at == std::string::npos) return "";
  ++at;
  std::string line;
  for (char c : text.substr(at, text.find('\n', at) - at)) {
    if (c != ' ' || (!line.empty() && line.back() != ' ')) line += c;
  }
  return line;
}

bool IsPng(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  char signature[8] = {};
  in.read(signature, 8);
  return in && std::string(signature, 8) == "\x89PNG\r\n\x1a\n";
}

TEST(StudyReportTest, WritesReportSeriesAndFiguresFromCurves) {
  TestDir dir;
  dir.Write(kCurvesFile, kCurves);
  dir.Write(kStudySpecFile, "budget: 2000\n");
  const StudyReportFiles files = WriteStudyReport(dir.path());

  std::ifstream in(dir.path() / kReportFile);
  std::stringstream written;
  written << in.rdbuf();
  const std::string text = written.str();
  EXPECT_EQ(text, files.text);
  EXPECT_NE(text.find(FormatCalibrationTable(actors::CalibrationTable())), std::string::npos);
  EXPECT_NE(text.find("Study \"gated\": baseline vs gated, 3 paired seeds"), std::string::npos);
  EXPECT_NE(text.find("Study \"ungated\": baseline vs ungated, 3 paired seeds"), std::string::npos);
  // Gated final returns: d = (-19, -25, -20), t = -11.49.
  const std::string gated = text.substr(text.find("Study \"gated\""));
  EXPECT_EQ(Line(gated, "    return"), "return -31.00 -52.33 -21.33 -11.49 bypass loses");
  // Steps to threshold: baseline 2000, 1000, 2000; gated never, censored at 2000.
  // d = (0, 1000, 0): t = 333.3 / (577.4 / sqrt(3)) = 1.
  EXPECT_EQ(Line(gated, "    steps_to_threshold"),
            "steps_to_threshold 1667 2000 +333 1.00 no effect");
  // The ungated arm saturates: a mechanism effect, with no better side.
  const std::string ungated = text.substr(text.find("Study \"ungated\""));
  EXPECT_NE(Line(ungated, "    sat_frac").find("bypass higher"), std::string::npos)
      << Line(ungated, "    sat_frac");
  EXPECT_NE(gated.find("Effective action cap of the mean final return: baseline"),
            std::string::npos);
  // Seed 3's ungated run ended before the budget.
  EXPECT_NE(Line(text, "     3  ungated").find("*"), std::string::npos);

  std::ifstream series(files.series);
  std::string header, first;
  std::getline(series, header);
  std::getline(series, first);
  EXPECT_EQ(header, "arm,step,seeds,return_mean,return_se,sat_frac_mean,sat_frac_se");
  EXPECT_EQ(first.substr(0, first.find(',', first.find(',', 11) + 1)),
            "baseline,0,3,-196.66666666666666");

  if (files.figures_error.find("no Python with matplotlib") != std::string::npos) {
    GTEST_SKIP() << files.figures_error;
  }
  EXPECT_EQ(files.figures_error, "");
  ASSERT_EQ(files.figures.size(), 2u);
  EXPECT_EQ(files.figures[0], dir.path() / "figure_gated.png");
  EXPECT_EQ(files.figures[1], dir.path() / "figure_ungated.png");
  for (const auto& figure : files.figures) EXPECT_TRUE(IsPng(figure)) << figure;
}

TEST(StudyReportTest, PairsOnlySeedsWithBothArms) {
  std::vector<CurvePoint> curves;
  for (auto [seed, arm] : {std::pair<uint64_t, const char*>{1, "baseline"},
                           {2, "baseline"},
                           {1, "gated"},
                           {3, "gated"}}) {
    CurvePoint point;
    point.seed = seed;
    point.arm = arm;
    point.step = 1000;
    point.ret = -40;
    curves.push_back(point);
  }
  StudyPlan plan;
  plan.budget = 1000;
  plan.return_threshold = -35;
  plan.bypass_arms = {"gated"};
  const std::string text = FormatStudyReport(curves, plan, actors::CalibrationTable());
  EXPECT_NE(text.find("Study \"gated\": baseline vs gated, 1 paired seeds"), std::string::npos);
  EXPECT_NE(text.find("Left out, unpaired: seed 2 (no gated run), seed 3 (no baseline run)"),
            std::string::npos)
      << text;
  // One pair has no spread to measure.
  EXPECT_EQ(Line(text, "    return"), "return -40.00 -40.00 +0.00 n/a no effect");
}

TEST(StudyReportTest, RunReportNamesTheMissingCurves) {
  TestDir dir;
  std::ostringstream out;
  EXPECT_EQ(RunReport(dir.path().string(), out), 1);
  EXPECT_NE(out.str().find((dir.path() / kCurvesFile).string()), std::string::npos) << out.str();
  EXPECT_FALSE(std::filesystem::exists(dir.path() / kReportFile));
}

TEST(StudyReportTest, RunReportPrintsWhatItWrote) {
  TestDir dir;
  dir.Write(kCurvesFile, kCurves);
  std::ostringstream out;
  const int status = RunReport(dir.path().string(), out);
  EXPECT_NE(out.str().find("wrote " + (dir.path() / kReportFile).string()), std::string::npos);
  // Without study.txtpb the budget is the last evaluation step.
  EXPECT_NE(out.str().find("budget 2000 environment steps"), std::string::npos);
  if (out.str().find("no Python with matplotlib") != std::string::npos) {
    GTEST_SKIP() << out.str();
  }
  EXPECT_EQ(status, 0) << out.str();
}

}  // namespace
}  // namespace unthrottle::study
