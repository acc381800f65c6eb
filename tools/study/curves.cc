#include "tools/study/curves.h"

#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <system_error>
#include <type_traits>

#include "tools/study/text_file.h"

namespace unthrottle::study {
namespace {

constexpr const char* kColumns[] = {
    "seed", "arm", "step", "return", "reach_rate", "mean_abs_action", "sat_frac", "p95_abs_action"};
constexpr int kColumnCount = 8;

std::string Trim(const std::string& text) {
  const auto first = text.find_first_not_of(" \t\r");
  if (first == std::string::npos) return "";
  const auto last = text.find_last_not_of(" \t\r");
  return text.substr(first, last - first + 1);
}

std::vector<std::string> SplitFields(const std::string& line) {
  std::vector<std::string> fields;
  std::string field;
  std::istringstream in(line);
  while (std::getline(in, field, ',')) fields.push_back(Trim(field));
  if (!line.empty() && line.back() == ',') fields.push_back("");
  return fields;
}

template <class T>
T ParseNumber(const std::string& text, const std::string& where, const char* column) {
  T value{};
  const char* end = text.data() + text.size();
  const auto [ptr, error] = std::from_chars(text.data(), end, value);
  if (error != std::errc() || ptr != end || text.empty()) {
    throw std::runtime_error(where + ": column '" + column + "': not a number: '" + text + "'");
  }
  if constexpr (std::is_floating_point_v<T>) {
    if (!std::isfinite(value)) {
      throw std::runtime_error(where + ": column '" + column + "': not finite: '" + text + "'");
    }
  }
  return value;
}

template <class T>
std::string Shortest(T value) {
  char buffer[64];
  const auto [ptr, error] = std::to_chars(buffer, buffer + sizeof buffer, value);
  return std::string(buffer, ptr);
}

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
  std::string line;
  int line_number = 0;
  bool header_seen = false;
  while (std::getline(in, line)) {
    ++line_number;
    if (Trim(line).empty()) continue;
    const std::string where = source + ":" + std::to_string(line_number);
    const std::vector<std::string> fields = SplitFields(line);
    if (!header_seen) {
      bool matches = fields.size() == kColumnCount;
      for (int i = 0; matches && i < kColumnCount; ++i) matches = fields[i] == kColumns[i];
      if (!matches) {
        throw std::runtime_error(where + ": expected the header '" + kCurvesHeader + "', got '" +
                                 Trim(line) + "'");
      }
      header_seen = true;
      continue;
    }
    if (fields.size() != kColumnCount) {
      throw std::runtime_error(where + ": expected 8 fields, got " + std::to_string(fields.size()));
    }
    CurvePoint point;
    point.seed = ParseNumber<uint64_t>(fields[0], where, kColumns[0]);
    point.arm = fields[1];
    if (point.arm.empty()) throw std::runtime_error(where + ": column 'arm': empty");
    point.step = ParseNumber<int64_t>(fields[2], where, kColumns[2]);
    if (point.step < 0) throw std::runtime_error(where + ": column 'step': negative");
    point.ret = ParseNumber<double>(fields[3], where, kColumns[3]);
    point.reach_rate = ParseNumber<double>(fields[4], where, kColumns[4]);
    point.mean_abs_action = ParseNumber<double>(fields[5], where, kColumns[5]);
    point.sat_frac = ParseNumber<double>(fields[6], where, kColumns[6]);
    point.p95_abs_action = ParseNumber<double>(fields[7], where, kColumns[7]);
    points.push_back(std::move(point));
  }
  if (!header_seen)
    throw std::runtime_error(source + ": empty, expected the header '" +
                             std::string(kCurvesHeader) + "'");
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
    if (p.arm.empty() || p.arm.find_first_of(",\r\n") != std::string::npos) {
      throw std::invalid_argument("WriteCurves: arm name '" + p.arm +
                                  "' is empty or holds a comma or line break");
    }
    text += Shortest(p.seed) + "," + p.arm + "," + Shortest(p.step) + "," + Shortest(p.ret) + "," +
            Shortest(p.reach_rate) + "," + Shortest(p.mean_abs_action) + "," +
            Shortest(p.sat_frac) + "," + Shortest(p.p95_abs_action) + "\n";
  }
  WriteTextFile(path, text);
}

}  // namespace unthrottle::study
