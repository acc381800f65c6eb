#include "tools/study/drive_curves.h"

#include <fstream>
#include <stdexcept>

#include "tools/study/csv.h"
#include "tools/study/text_file.h"

namespace unthrottle::study {
namespace {

std::vector<std::string> Columns() {
  std::vector<std::string> columns = {"setting", "arm", "seed", "step"};
  columns.insert(columns.end(), kDriveMetrics.begin(), kDriveMetrics.end());
  return columns;
}

}  // namespace

DrivePoint DrivePointFromEval(const std::string& setting, const std::string& arm, uint64_t seed,
                              const msg::EvalResult& eval) {
  DrivePoint point{setting, arm, seed, static_cast<int64_t>(eval.env_step()), {}};
  for (const std::string& name : kDriveMetrics) {
    const auto found = eval.metrics().find(name);
    if (found == eval.metrics().end()) {
      throw std::invalid_argument("evaluation at step " + std::to_string(eval.env_step()) +
                                  " has no metric '" + name + "' (is it a driving run?)");
    }
    point.values.push_back(found->second);
  }
  return point;
}

std::vector<DrivePoint> ParseDriveCurves(std::istream& in, const std::string& source) {
  const std::vector<std::string> columns = Columns();
  std::vector<DrivePoint> points;
  for (const CsvRow& row : ParseCsv(in, source, columns)) {
    DrivePoint point;
    point.setting = row.fields[0];
    point.arm = row.fields[1];
    if (point.setting.empty()) throw std::runtime_error(row.where + ": column 'setting': empty");
    if (point.arm.empty()) throw std::runtime_error(row.where + ": column 'arm': empty");
    point.seed = ParseCsvNumber<uint64_t>(row.fields[2], row.where, columns[2]);
    point.step = ParseCsvNumber<int64_t>(row.fields[3], row.where, columns[3]);
    if (point.step < 0) throw std::runtime_error(row.where + ": column 'step': negative");
    for (size_t i = 4; i < columns.size(); ++i)
      point.values.push_back(ParseCsvNumber<double>(row.fields[i], row.where, columns[i]));
    points.push_back(std::move(point));
  }
  return points;
}

std::vector<DrivePoint> ReadDriveCurves(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path.string() + ": cannot open the curves file");
  return ParseDriveCurves(in, path.string());
}

void WriteDriveCurves(const std::filesystem::path& path, const std::vector<DrivePoint>& points) {
  std::string text = CsvHeader(Columns()) + "\n";
  for (const DrivePoint& p : points) {
    RequireCsvName(p.setting, "WriteDriveCurves: setting");
    RequireCsvName(p.arm, "WriteDriveCurves: arm");
    if (p.values.size() != kDriveMetrics.size())
      throw std::invalid_argument("WriteDriveCurves: a point of " + p.setting + "/" + p.arm +
                                  " has " + std::to_string(p.values.size()) + " metrics, not " +
                                  std::to_string(kDriveMetrics.size()));
    text += p.setting + "," + p.arm + "," + ShortestNumber(p.seed) + "," + ShortestNumber(p.step);
    for (double value : p.values) text += "," + ShortestNumber(value);
    text += "\n";
  }
  WriteTextFile(path, text);
}

}  // namespace unthrottle::study
