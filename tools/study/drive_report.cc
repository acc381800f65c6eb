#include "tools/study/drive_report.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <map>
#include <set>
#include <stdexcept>

#include "tools/study/csv.h"
#include "tools/study/figures.h"
#include "tools/study/paired_stats.h"
#include "tools/study/text_file.h"
#include "tools/study/text_proto.h"

namespace unthrottle::study {
namespace {

// Which way is better for each outcome metric (kDriveMetrics order).
constexpr Better kOutcomeBetter[kDriveOutcomeMetrics] = {Better::kHigher, Better::kHigher,
                                                         Better::kLower, Better::kLower};
constexpr int kOutcomeDecimals[kDriveOutcomeMetrics] = {2, 3, 3, 3};
const char* const kArms[] = {kDriveBaselineArm, kDriveBypassArm};
// The learner's diagnostics the report prints over training, in this order (the per-dimension
// ones for every dimension found).
const char* const kDiagnostics[] = {"alpha", "bypass_grad_ratio"};
const char* const kDiagnosticsPerDimension[] = {"sat_frac/", "mask_frac/", "w_abs/",
                                                "into_wall_frac/"};

using Run = std::map<int64_t, const DrivePoint*>;  // by step; a later row of a step wins
using Arm = std::map<uint64_t, Run>;               // by seed
using Setting = std::map<std::string, Arm>;        // by arm

std::string FormatT(double t) {
  if (std::isnan(t)) return "n/a";
  if (std::isinf(t)) return t > 0 ? "inf" : "-inf";
  return std::abs(t) < 1e4 ? fmt::format("{:.2f}", t) : fmt::format("{:.2e}", t);
}

double Mean(const std::vector<double>& values) {
  double sum = 0;
  for (double v : values) sum += v;
  return values.empty() ? 0.0 : sum / static_cast<double>(values.size());
}

// The last `n` evaluations of a run, oldest first.
std::vector<const DrivePoint*> LastEvaluations(const Run& run, int n) {
  std::vector<const DrivePoint*> last;
  for (auto it = run.rbegin(); it != run.rend() && static_cast<int>(last.size()) < n; ++it)
    last.push_back(it->second);
  std::reverse(last.begin(), last.end());
  return last;
}

// Per metric, the mean over the run's last `n` evaluations.
std::vector<double> LastMeans(const Run& run, int n) {
  const std::vector<const DrivePoint*> last = LastEvaluations(run, n);
  std::vector<double> means(kDriveMetrics.size(), 0.0);
  for (const DrivePoint* point : last)
    for (size_t m = 0; m < means.size(); ++m) means[m] += point->values[m] / last.size();
  return means;
}

std::vector<uint64_t> PairedSeeds(const Setting& setting) {
  std::vector<uint64_t> seeds;
  const auto base = setting.find(kDriveBaselineArm);
  const auto bypass = setting.find(kDriveBypassArm);
  if (base == setting.end() || bypass == setting.end()) return seeds;
  for (const auto& [seed, run] : base->second)
    if (bypass->second.count(seed)) seeds.push_back(seed);
  return seeds;
}

std::string FormatLastEvaluations(const Setting& setting, const std::vector<uint64_t>& paired,
                                  int n) {
  std::string text = fmt::format(
      "  Last {} evaluations: mean over them, then over seeds; d = bypass - baseline, t over "
      "the {} paired seeds\n    {:<18} {:>10} {:>10} {:>10} {:>7}\n",
      n, paired.size(), "metric", kDriveBaselineArm, kDriveBypassArm, "d", "t");
  std::map<std::string, std::vector<std::vector<double>>> arm_means;  // arm -> seed -> metric
  for (const char* arm : kArms) {
    const auto found = setting.find(arm);
    if (found == setting.end()) continue;
    for (const auto& [seed, run] : found->second) arm_means[arm].push_back(LastMeans(run, n));
  }
  for (int m = 0; m < kDriveOutcomeMetrics; ++m) {
    std::string cells;
    for (const char* arm : kArms) {
      std::vector<double> values;
      for (const auto& means : arm_means[arm]) values.push_back(means[m]);
      cells += values.empty() ? fmt::format(" {:>10}", "-")
                              : fmt::format(" {:>10.{}f}", Mean(values), kOutcomeDecimals[m]);
    }
    std::string paired_cells = fmt::format(" {:>10} {:>7}", "-", "-");
    if (!paired.empty()) {
      std::vector<double> base, bypass;
      for (uint64_t seed : paired) {
        base.push_back(LastMeans(setting.at(kDriveBaselineArm).at(seed), n)[m]);
        bypass.push_back(LastMeans(setting.at(kDriveBypassArm).at(seed), n)[m]);
      }
      const PairedComparison c = ComparePaired(base, bypass, kOutcomeBetter[m]);
      paired_cells =
          fmt::format(" {:>+10.{}f} {:>7}", c.mean_diff, kOutcomeDecimals[m], FormatT(c.t));
    }
    text += fmt::format("    {:<18}{}{}\n", kDriveMetrics[m], cells, paired_cells);
  }
  return text;
}

std::string FormatDifferenceSeries(const Setting& setting, const std::vector<uint64_t>& paired,
                                   int64_t warm_up) {
  if (paired.empty()) return "  Paired difference series: no seed has runs of both arms\n";
  // Steps after the warm-up that every paired seed of both arms evaluated.
  std::set<int64_t> steps;
  for (const auto& [step, point] : setting.at(kDriveBaselineArm).at(paired.front()))
    if (step > warm_up) steps.insert(step);
  for (uint64_t seed : paired) {
    for (auto it = steps.begin(); it != steps.end();) {
      const bool both = setting.at(kDriveBaselineArm).at(seed).count(*it) &&
                        setting.at(kDriveBypassArm).at(seed).count(*it);
      it = both ? std::next(it) : steps.erase(it);
    }
  }
  std::string text = fmt::format(
      "  Paired difference series d(step) = bypass - baseline, mean over the {} paired seeds,\n"
      "  at the {} evaluations after the warm-up (step > {}). A ranking signal, not a test:\n"
      "  successive evaluations of one run are correlated, so t overstates the evidence.\n",
      paired.size(), steps.size(), warm_up);
  if (steps.empty()) return text + "    no evaluation after the warm-up\n";
  // series[m][i]: metric m at the i-th step, per arm.
  std::vector<std::vector<double>> base(kDriveOutcomeMetrics), bypass(kDriveOutcomeMetrics);
  for (int64_t step : steps) {
    for (int m = 0; m < kDriveOutcomeMetrics; ++m) {
      std::vector<double> b, p;
      for (uint64_t seed : paired) {
        b.push_back(setting.at(kDriveBaselineArm).at(seed).at(step)->values[m]);
        p.push_back(setting.at(kDriveBypassArm).at(seed).at(step)->values[m]);
      }
      base[m].push_back(Mean(b));
      bypass[m].push_back(Mean(p));
    }
  }
  text += fmt::format("    {:<18} {:>10} {:>7}  {}\n", "metric", "mean d", "t", "ranking");
  for (int m = 0; m < kDriveOutcomeMetrics; ++m) {
    const PairedComparison c = ComparePaired(base[m], bypass[m], kOutcomeBetter[m]);
    text += fmt::format("    {:<18} {:>+10.{}f} {:>7}  {}\n", kDriveMetrics[m], c.mean_diff,
                        kOutcomeDecimals[m], FormatT(c.t), VerdictText(c.verdict));
  }
  text += fmt::format("    {:>10}", "step");
  for (int m = 0; m < kDriveOutcomeMetrics; ++m)
    text += fmt::format(" {:>17}", "d " + kDriveMetrics[m]);
  text += "\n";
  size_t i = 0;
  for (int64_t step : steps) {
    text += fmt::format("    {:>10}", step);
    for (int m = 0; m < kDriveOutcomeMetrics; ++m)
      text += fmt::format(" {:>+17.{}f}", bypass[m][i] - base[m][i], kOutcomeDecimals[m]);
    text += "\n";
    ++i;
  }
  return text;
}

// training values of one setting: arm -> name -> step -> values over seeds.
using TrainingTable =
    std::map<std::string, std::map<std::string, std::map<int64_t, std::vector<double>>>>;

std::string FormatBlame(const TrainingTable& training) {
  std::string text =
      "  Blame: share of transitions sent with blame 1, per action dimension "
      "(whole run, mean over seeds)\n";
  bool any = false;
  for (const char* arm : kArms) {
    const auto found = training.find(arm);
    if (found == training.end()) continue;
    std::string cells;
    for (const auto& [name, by_step] : found->second) {
      if (name.rfind("blamed_frac/", 0) != 0) continue;
      std::vector<double> values;
      for (const auto& [step, seeds] : by_step)
        values.insert(values.end(), seeds.begin(), seeds.end());
      cells += fmt::format("  dim {} {:.4f}", name.substr(12), Mean(values));
    }
    if (cells.empty()) continue;
    any = true;
    text += fmt::format("    {:<10}{}\n", arm, cells);
  }
  return any ? text : text + "    no actor stats recorded\n";
}

std::string FormatDiagnostics(const TrainingTable& training) {
  std::string text;
  for (const char* arm : kArms) {
    const auto found = training.find(arm);
    if (found == training.end()) continue;
    const auto& names = found->second;
    std::vector<std::string> columns;
    for (const char* name : kDiagnostics)
      if (names.count(name)) columns.push_back(name);
    for (const char* prefix : kDiagnosticsPerDimension)
      for (const auto& [name, by_step] : names)
        if (name.rfind(prefix, 0) == 0) columns.push_back(name);
    if (columns.empty()) continue;
    std::set<int64_t> steps;
    for (const std::string& column : columns)
      for (const auto& [step, values] : names.at(column)) steps.insert(step);
    text += fmt::format(
        "  Learner diagnostics over training, {} (mean over the evaluation interval ending at "
        "step, then over seeds; /d: action dimension)\n    {:>10}",
        arm, "step");
    for (const std::string& column : columns) text += fmt::format(" {:>17}", column);
    text += "\n";
    for (int64_t step : steps) {
      text += fmt::format("    {:>10}", step);
      for (const std::string& column : columns) {
        const auto& by_step = names.at(column);
        const auto values = by_step.find(step);
        text += values == by_step.end() ? fmt::format(" {:>17}", "-")
                                        : fmt::format(" {:>17.4g}", Mean(values->second));
      }
      text += "\n";
    }
  }
  return text.empty() ? "  Learner diagnostics: no learner stats recorded\n" : text;
}

std::string FormatWarm(const DriveStudySpec& spec) {
  if (!spec.has_warm()) return "Warm checkpoint: not recorded\n";
  const WarmCheckpoint& warm = spec.warm();
  std::string text = fmt::format(
      "Warm checkpoint: {} ({} environment steps of vanilla SAC), alpha {:.6g} (log_alpha "
      "{:.6g})\n  held out, density {}, {} episodes:",
      warm.path(), warm.env_steps(), std::exp(warm.log_alpha()), warm.log_alpha(),
      warm.traffic_density(), warm.eval_episodes());
  for (int m = 0; m < kDriveOutcomeMetrics; ++m) {
    const auto found = warm.held_out().find(kDriveMetrics[m]);
    if (found != warm.held_out().end())
      text += fmt::format(" {} {:.{}f}", kDriveMetrics[m], found->second, kOutcomeDecimals[m]);
  }
  return text + "\n";
}

// For a setting evaluated on the warm run's block (its density and episodes): whether every
// run's step-0 evaluation is the checkpoint's own held-out evaluation, as a warm start must
// give.
std::string FormatWarmStartCheck(const Setting& setting, const DriveSetting& described,
                                 const DriveStudySpec& spec) {
  const WarmCheckpoint& warm = spec.warm();
  if (!spec.has_warm() || described.traffic_density() != warm.traffic_density() ||
      described.eval_episodes() != warm.eval_episodes())
    return "";
  int runs = 0, differ = 0;
  double largest = 0;
  for (const auto& [arm, seeds] : setting) {
    for (const auto& [seed, run] : seeds) {
      const auto start = run.find(0);
      if (start == run.end()) continue;
      ++runs;
      bool equal = true;
      for (int m = 0; m < kDriveOutcomeMetrics; ++m) {
        const auto held_out = warm.held_out().find(kDriveMetrics[m]);
        if (held_out == warm.held_out().end()) continue;
        const double difference = std::abs(start->second->values[m] - held_out->second);
        largest = std::max(largest, difference);
        equal = equal && difference == 0;
      }
      differ += equal ? 0 : 1;
    }
  }
  if (runs == 0) return "  warm start: no step-0 evaluation to compare with the checkpoint's\n";
  if (differ == 0)
    return fmt::format(
        "  warm start: every step-0 evaluation equals the checkpoint's held-out one ({} runs)\n",
        runs);
  return fmt::format(
      "  warm start: {} of {} step-0 evaluations DIFFER from the checkpoint's held-out one "
      "(largest difference {:.6g})\n",
      differ, runs, largest);
}

std::string FigureName(const std::string& setting) {
  std::string name = "figure_";
  for (char c : setting)
    name += std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '.' ? c : '_';
  return name + ".png";
}

std::vector<std::string> SettingOrder(const std::map<std::string, Setting>& by_setting,
                                      const DriveStudySpec& spec) {
  std::vector<std::string> order;
  for (const DriveSetting& setting : spec.settings())
    if (by_setting.count(setting.name())) order.push_back(setting.name());
  for (const auto& [name, setting] : by_setting)
    if (std::find(order.begin(), order.end(), name) == order.end()) order.push_back(name);
  return order;
}

std::map<std::string, Setting> GroupBySetting(const std::vector<DrivePoint>& curves) {
  std::map<std::string, Setting> by_setting;
  for (const DrivePoint& point : curves)
    by_setting[point.setting][point.arm][point.seed][point.step] = &point;
  return by_setting;
}

// The figures' data: at each of an arm's last `n` evaluation steps, mean and standard error
// over seeds of each outcome metric.
std::string LastEvaluationsCsv(const std::map<std::string, Setting>& by_setting, int n) {
  std::string text = "setting,arm,step,seeds,metric,mean,se\n";
  for (const auto& [name, setting] : by_setting) {
    for (const auto& [arm, seeds] : setting) {
      std::set<int64_t> steps;
      for (const auto& [seed, run] : seeds)
        for (const auto& [step, point] : run) steps.insert(step);
      std::vector<int64_t> last(steps.begin(), steps.end());
      if (static_cast<int>(last.size()) > n) last.erase(last.begin(), last.end() - n);
      for (int64_t step : last) {
        for (int m = 0; m < kDriveOutcomeMetrics; ++m) {
          std::vector<double> values;
          for (const auto& [seed, run] : seeds)
            if (const auto found = run.find(step); found != run.end())
              values.push_back(found->second->values[m]);
          const auto [mean, se] = MeanAndStandardError(values);
          text += fmt::format("{},{},{},{},{},{},{}\n", name, arm, step, values.size(),
                              kDriveMetrics[m], ShortestNumber(mean), ShortestNumber(se));
        }
      }
    }
  }
  return text;
}

}  // namespace

DriveStudySpec LoadDriveStudySpec(const std::filesystem::path& path) {
  DriveStudySpec spec;
  ReadTextProto(path, "the driving study's description", &spec);
  return spec;
}

void SaveDriveStudySpec(const std::filesystem::path& path, const DriveStudySpec& spec) {
  WriteTextProto(path, spec);
}

std::string FormatDriveReport(const std::vector<DrivePoint>& curves,
                              const std::vector<TrainingValue>& training,
                              const DriveStudySpec& spec) {
  if (curves.empty()) throw std::invalid_argument("FormatDriveReport: no evaluations");
  const std::map<std::string, Setting> by_setting = GroupBySetting(curves);
  std::map<std::string, TrainingTable> training_by_setting;
  for (const TrainingValue& v : training)
    training_by_setting[v.setting][v.arm][v.name][v.step].push_back(v.value);
  const int n = std::max(1, spec.last_evaluations());

  std::string text = fmt::format(
      "unthrottle driving study report\n"
      "fine-tuning from the warm checkpoint, lockstep, one gradient step per environment step;\n"
      "budget {} environment steps per arm, evaluation every {} and at step 0, deterministic "
      "policy on the held-out block; warm-up (learning_starts) {} steps\n"
      "arms: baseline (SAC) and bypass (gated: blame on the last 100 transitions of failed "
      "episodes, band 0.9 to 0.999 of |mean action|)\n",
      spec.budget(), spec.eval_every(), spec.warm_up());
  text += FormatWarm(spec);
  for (const std::string& name : SettingOrder(by_setting, spec)) {
    const Setting& setting = by_setting.at(name);
    const auto described = std::find_if(spec.settings().begin(), spec.settings().end(),
                                        [&](const DriveSetting& s) { return s.name() == name; });
    const std::vector<uint64_t> paired = PairedSeeds(setting);
    text += fmt::format("\nSetting \"{}\"", name);
    if (described != spec.settings().end()) {
      text += fmt::format(": traffic density {}, entropy {}, {} evaluation episodes",
                          described->traffic_density(), described->entropy(),
                          described->eval_episodes());
    }
    text += fmt::format("; {} paired seeds\n", paired.size());
    if (described != spec.settings().end()) text += FormatWarmStartCheck(setting, *described, spec);
    for (const auto& [arm, seeds] : setting) {
      text += fmt::format("  {:<10} runs:", arm);
      for (const auto& [seed, run] : seeds)
        text +=
            fmt::format(" s{} ({} evaluations, last at {})", seed, run.size(), run.rbegin()->first);
      text += "\n";
    }
    text += FormatLastEvaluations(setting, paired, n);
    text += FormatDifferenceSeries(setting, paired, spec.warm_up());
    const TrainingTable& table = training_by_setting[name];
    text += FormatBlame(table);
    text += FormatDiagnostics(table);
  }
  return text;
}

bool IsDriveStudy(const std::filesystem::path& study_dir) {
  return std::filesystem::exists(study_dir / kDriveSpecFile);
}

StudyReportFiles WriteDriveReport(const std::filesystem::path& study_dir) {
  const DriveStudySpec spec = LoadDriveStudySpec(study_dir / kDriveSpecFile);
  const std::vector<DrivePoint> curves = ReadDriveCurves(study_dir / kDriveCurvesFile);
  if (curves.empty())
    throw std::runtime_error((study_dir / kDriveCurvesFile).string() + ": no evaluations");
  const std::filesystem::path training_path = study_dir / kTrainingFile;
  const std::vector<TrainingValue> training = std::filesystem::exists(training_path)
                                                  ? ReadTrainingValues(training_path)
                                                  : std::vector<TrainingValue>{};
  StudyReportFiles files;
  files.text = FormatDriveReport(curves, training, spec);
  files.report = study_dir / kReportFile;
  WriteTextFile(files.report, files.text);
  files.series = study_dir / kLastEvaluationsFile;
  const int n = std::max(1, spec.last_evaluations());
  WriteTextFile(files.series, LastEvaluationsCsv(GroupBySetting(curves), n));
  for (const std::string& name : SettingOrder(GroupBySetting(curves), spec)) {
    const std::filesystem::path png = study_dir / FigureName(name);
    files.figures_error = RunFigureScript(
        "plot_drive_study.py",
        {"--data", files.series.string(), "--setting", name, "--out", png.string(), "--title",
         fmt::format("setting \"{}\": last {} evaluations, mean +- s.e. over seeds", name, n)});
    if (!files.figures_error.empty()) break;
    files.figures.push_back(png);
  }
  return files;
}

}  // namespace unthrottle::study
