#include "tools/study/curves.h"

#include <fstream>
#include <stdexcept>

#include "tools/study/csv.h"
#include "tools/study/text_file.h"

namespace unthrottle::study {
namespace {

const std::vector<std::string> kColumns = {"seed",     "arm",      "step",          "return",
                                           "reach_rate", "mean_abs_action", "sat_frac",
                                           "p95_abs_action"};

double Metric(const msg::EvalResult& eval, const char* name) {
  const auto found = eval.metrics().find(name);
  if (found == eval.metrics().end()) {
    throw std::invalid_argument("evaluation at step " + std::to_string(eval.env_step()) +
                                " has no metric '" + name + "'");
  }
  return found->second;
}

}  // namespace

CurvePoint CurvePointFromEval(uint64_t seed, const std::string& arm, const msg::EvalResult& eval) {
  CurvePoint point;
  point.seed = seed;
  point.arm = arm;
  point.step = static_cast<int64_t>(eval.env_step());
  point.ret = Metric(eval, "return");
  point.reach_rate = Metric(eval, "reach_rate");
  point.mean_abs_action = Metric(eval, "mean_abs_action");
  point.sat_frac = Metric(eval, "sat_frac");
  point.p95_abs_action = Metric(eval, "p95_abs_action");
  return point;
}

std::vector<CurvePoint> ParseCurves(std::istream& in, const std::string& source) {
  std::vector<CurvePoint> points;
  for (const CsvRow& row : ParseCsv(in, source, kColumns)) {
    const auto number = [&row](int i) {
      return ParseCsvNumber<double>(row.fields[i], row.where, kColumns[i]);
    };
    CurvePoint point;
    point.seed = ParseCsvNumber<uint64_t>(row.fields[0], row.where, kColumns[0]);
    point.arm = row.fields[1];
    if (point.arm.empty()) throw std::runtime_error(row.where + ": column 'arm': empty");
    point.step = ParseCsvNumber<int64_t>(row.fields[2], row.where, kColumns[2]);
    if (point.step < 0) throw std::runtime_error(row.where + ": column 'step': negative");
    point.ret = number(3);
    point.reach_rate = number(4);
    point.mean_abs_action = number(5);
    point.sat_frac = number(6);
    point.p95_abs_action = number(7);
    points.push_back(std::move(point));
  }
  return points;
}

std::vector<CurvePoint> ReadCurves(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path.string() + ": cannot open the curves file");
  return ParseCurves(in, path.string());
}

void WriteCurves(const std::filesystem::path& path, const std::vector<CurvePoint>& points) {
  std::string text = std::string(kCurvesHeader) + "\n";
  for (const CurvePoint& p : points) {
    RequireCsvName(p.arm, "WriteCurves: arm name");
    text += ShortestNumber(p.seed) + "," + p.arm + "," + ShortestNumber(p.step) + "," +
            ShortestNumber(p.ret) + "," + ShortestNumber(p.reach_rate) + "," +
            ShortestNumber(p.mean_abs_action) + "," + ShortestNumber(p.sat_frac) + "," +
            ShortestNumber(p.p95_abs_action) + "\n";
  }
  WriteTextFile(path, text);
}

}  // namespace unthrottle::study
