#include "tools/study/report.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <map>
#include <set>
#include <stdexcept>

#include "tools/study/calibration.h"
#include "tools/study/drive_report.h"
#include "tools/study/figures.h"
#include "tools/study/paired_stats.h"
#include "tools/study/run_metrics.h"
#include "tools/study/series.h"
#include "tools/study/text_file.h"

namespace unthrottle::study {
namespace {

struct MetricRow {
  const char* name;
  double RunMetrics::*field;
  Better better;
  int decimals;
};

constexpr MetricRow kSampleEfficiency[] = {
    {"steps_to_threshold", &RunMetrics::steps_to_threshold, Better::kLower, 0},
    {"auc", &RunMetrics::auc, Better::kHigher, 2},
    {"reached_threshold", &RunMetrics::reached_threshold, Better::kHigher, 2},
};
constexpr MetricRow kFinal[] = {
    {"return", &RunMetrics::ret, Better::kHigher, 2},
    {"reach_rate", &RunMetrics::reach_rate, Better::kHigher, 3},
};
constexpr MetricRow kMechanism[] = {
    {"mean_abs_action", &RunMetrics::mean_abs_action, Better::kNeither, 3},
    {"sat_frac", &RunMetrics::sat_frac, Better::kNeither, 3},
    {"p95_abs_action", &RunMetrics::p95_abs_action, Better::kNeither, 3},
};

struct Run {
  RunCurve curve;
  RunMetrics metrics;
};

std::string FormatT(double t) {
  if (std::isnan(t)) return "n/a";
  if (std::isinf(t)) return t > 0 ? "inf" : "-inf";
  return std::abs(t) < 1e4 ? fmt::format("{:.2f}", t) : fmt::format("{:.2e}", t);
}

// Position of an arm in the report: baseline, the bypass arms in plan order, the rest.
int ArmRank(const std::string& arm, const StudyPlan& plan) {
  if (arm == kBaselineArm) return 0;
  const auto found = std::find(plan.bypass_arms.begin(), plan.bypass_arms.end(), arm);
  return 1 + static_cast<int>(found - plan.bypass_arms.begin());
}

std::string FormatRuns(const std::vector<Run>& runs, const StudyPlan& plan) {
  std::vector<const Run*> ordered;
  for (const Run& run : runs) ordered.push_back(&run);
  std::sort(ordered.begin(), ordered.end(), [&plan](const Run* a, const Run* b) {
    const int rank_a = ArmRank(a->curve.arm, plan), rank_b = ArmRank(b->curve.arm, plan);
    if (a->curve.seed != b->curve.seed) return a->curve.seed < b->curve.seed;
    if (rank_a != rank_b) return rank_a < rank_b;
    return a->curve.arm < b->curve.arm;
  });
  std::string text = fmt::format(
      "Runs (steps_to_threshold is the budget, {}, when the threshold was never reached)\n"
      "  {:>4}  {:<10} {:>5}  {:>18}  {:>7}  {:>8}  {:>8}  {:>10}  {:>15}  {:>8}  {:>14}\n",
      plan.budget, "seed", "arm", "evals", "steps_to_threshold", "reached", "auc", "return",
      "reach_rate", "mean_abs_action", "sat_frac", "p95_abs_action");
  bool incomplete = false;
  for (const Run* run : ordered) {
    const RunMetrics& m = run->metrics;
    const bool short_run = m.final_step < plan.budget;
    incomplete = incomplete || short_run;
    text += fmt::format(
        "  {:>4}  {:<10} {:>5}  {:>18.0f}  {:>7.0f}  {:>8.2f}  {:>8.2f}  {:>10.3f}  {:>15.3f}  "
        "{:>8.3f}  {:>14.3f}{}\n",
        run->curve.seed, run->curve.arm, run->curve.points.size(), m.steps_to_threshold,
        m.reached_threshold, m.auc, m.ret, m.reach_rate, m.mean_abs_action, m.sat_frac,
        m.p95_abs_action, short_run ? "  *" : "");
  }
  if (incomplete) {
    text += fmt::format("  * incomplete: the last evaluation comes before the budget ({} steps)\n",
                        plan.budget);
  }
  return text;
}

std::string FormatTable(const char* title, const MetricRow* rows, int count,
                        const std::vector<const Run*>& baseline,
                        const std::vector<const Run*>& bypass, const std::string& arm,
                        std::map<std::string, PairedComparison>& results) {
  const int width = std::max<int>(10, static_cast<int>(arm.size()));
  std::string text = fmt::format("  {:<28}  {:>10}  {:>{}}  {:>10}  {:>7}  {}\n", title,
                                 kBaselineArm, arm, width, "d", "t", "verdict");
  for (int r = 0; r < count; ++r) {
    const MetricRow& row = rows[r];
    std::vector<double> base_values, bypass_values;
    for (const Run* run : baseline) base_values.push_back(run->metrics.*row.field);
    for (const Run* run : bypass) bypass_values.push_back(run->metrics.*row.field);
    const PairedComparison c = ComparePaired(base_values, bypass_values, row.better);
    results[row.name] = c;
    text += fmt::format("    {:<26}  {:>10.{}f}  {:>{}.{}f}  {:>+10.{}f}  {:>7}  {}\n", row.name,
                        c.baseline_mean, row.decimals, c.bypass_mean, width, row.decimals,
                        c.mean_diff, row.decimals, FormatT(c.t), VerdictText(c.verdict));
  }
  return text;
}

std::string FormatStudy(const std::string& arm, const std::map<uint64_t, const Run*>& baseline,
                        const std::map<uint64_t, const Run*>& bypass,
                        const std::vector<actors::CalibrationPoint>& calibration) {
  std::vector<const Run*> paired_base, paired_bypass;
  std::vector<std::string> unpaired;
  std::set<uint64_t> seeds;
  for (const auto& [seed, run] : baseline) seeds.insert(seed);
  for (const auto& [seed, run] : bypass) seeds.insert(seed);
  for (uint64_t seed : seeds) {
    const auto base = baseline.find(seed);
    const auto other = bypass.find(seed);
    if (base != baseline.end() && other != bypass.end()) {
      paired_base.push_back(base->second);
      paired_bypass.push_back(other->second);
    } else {
      unpaired.push_back(
          fmt::format("seed {} (no {} run)", seed, base == baseline.end() ? kBaselineArm : arm));
    }
  }
  std::string text = fmt::format("Study \"{}\": {} vs {}, {} paired seeds\n", arm, kBaselineArm,
                                 arm, paired_base.size());
  if (paired_base.empty()) return text + "  no seed has runs of both arms: nothing to compare\n";

  std::map<std::string, PairedComparison> results;
  text += FormatTable("Sample efficiency", kSampleEfficiency, 3, paired_base, paired_bypass, arm,
                      results);
  text += FormatTable("Final evaluation", kFinal, 2, paired_base, paired_bypass, arm, results);
  text += FormatTable("Mechanism (no better side)", kMechanism, 3, paired_base, paired_bypass, arm,
                      results);
  const PairedComparison& final_return = results.at("return");
  text += fmt::format(
      "  Effective action cap of the mean final return: {} {:.2f} (return {:.2f}), {} {:.2f} "
      "(return {:.2f})\n",
      kBaselineArm, actors::EffectiveCap(calibration, final_return.baseline_mean),
      final_return.baseline_mean, arm, actors::EffectiveCap(calibration, final_return.bypass_mean),
      final_return.bypass_mean);
  if (!unpaired.empty()) {
    text += "  Left out, unpaired:";
    for (std::size_t i = 0; i < unpaired.size(); ++i) text += (i ? ", " : " ") + unpaired[i];
    text += "\n";
  }
  return text;
}

std::string FigureName(const std::string& arm) {
  std::string name = "figure_";
  for (char c : arm) name += std::isalnum(static_cast<unsigned char>(c)) || c == '-' ? c : '_';
  return name + ".png";
}

}  // namespace

std::string FormatStudyReport(const std::vector<CurvePoint>& curves, const StudyPlan& plan,
                              const std::vector<actors::CalibrationPoint>& calibration) {
  std::vector<Run> runs;
  for (RunCurve& curve : GroupRuns(curves)) {
    const RunMetrics metrics = ComputeRunMetrics(curve, plan.budget, plan.return_threshold);
    runs.push_back({std::move(curve), metrics});
  }
  std::map<std::string, std::map<uint64_t, const Run*>> by_arm;
  for (const Run& run : runs) by_arm[run.curve.arm][run.curve.seed] = &run;

  std::string text = fmt::format(
      "unthrottle study report\n"
      "budget {} environment steps; threshold: return >= {}; verdict when |t| > {} over "
      "paired seeds, d = bypass - baseline\n\n",
      plan.budget, plan.return_threshold, kVerdictT);
  text += FormatCalibrationTable(calibration);
  text += fmt::format(
      "  Effective action cap: a return read on this table by linear interpolation, clamped "
      "to [{:.1f}, {:.1f}]\n\n",
      calibration.back().cap, calibration.front().cap);
  text += FormatRuns(runs, plan);
  for (const std::string& arm : plan.bypass_arms) {
    text += "\n" + FormatStudy(arm, by_arm[kBaselineArm], by_arm[arm], calibration);
  }
  std::vector<std::string> extra;
  for (const auto& [arm, seeds] : by_arm) {
    if (arm != kBaselineArm && ArmRank(arm, plan) > static_cast<int>(plan.bypass_arms.size())) {
      extra.push_back(arm);
    }
  }
  if (!extra.empty()) {
    text += "\nArms in no study:";
    for (const std::string& arm : extra) text += " " + arm;
    text += "\n";
  }
  return text;
}

StudyReportFiles WriteStudyReport(const std::filesystem::path& study_dir) {
  const std::filesystem::path curves_path = study_dir / kCurvesFile;
  const std::vector<CurvePoint> curves = ReadCurves(curves_path);
  const std::filesystem::path spec_path = study_dir / kStudySpecFile;
  const StudySpec spec =
      std::filesystem::exists(spec_path) ? LoadStudySpec(spec_path) : StudySpec();
  const StudyPlan plan = PlanStudy(spec, curves, curves_path.string());
  const std::vector<actors::CalibrationPoint> calibration = actors::CalibrationTable();

  StudyReportFiles files;
  files.text = FormatStudyReport(curves, plan, calibration);
  files.report = study_dir / kReportFile;
  WriteTextFile(files.report, files.text);
  files.series = study_dir / kSeriesFile;
  WriteSeries(files.series, ComputeSeries(GroupRuns(curves)));

  for (const std::string& arm : plan.bypass_arms) {
    FigureRequest request;
    request.series_csv = files.series;
    request.output_png = study_dir / FigureName(arm);
    request.baseline_arm = kBaselineArm;
    request.bypass_arm = arm;
    request.reference_return = calibration.front().ret;  // cap 1.0
    request.title = fmt::format("study \"{}\": {} vs {}", arm, kBaselineArm, arm);
    files.figures_error = DrawStudyFigure(request);
    // The reason (no interpreter, no matplotlib) would be the same for the next study.
    if (!files.figures_error.empty()) break;
    files.figures.push_back(request.output_png);
  }
  return files;
}

int RunReport(const std::string& dir, std::ostream& out) {
  try {
    const StudyReportFiles files = IsDriveStudy(dir) ? WriteDriveReport(dir) : WriteStudyReport(dir);
    out << files.text << "\nwrote " << files.report.string() << "\nwrote " << files.series.string()
        << "\n";
    for (const auto& figure : files.figures) out << "wrote " << figure.string() << "\n";
    if (!files.figures_error.empty()) {
      out << "figures not made: " << files.figures_error << "\n";
      return 1;
    }
    return 0;
  } catch (const std::exception& error) {
    out << "report: " << error.what() << "\n";
    return 1;
  }
}

}  // namespace unthrottle::study
