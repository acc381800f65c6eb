#include "deploy/curve_file.h"

#include <fstream>
#include <sstream>
#include <stdexcept>

namespace unthrottle::deploy {
namespace {

std::vector<std::string> SplitCommas(const std::string& line) {
  std::vector<std::string> fields;
  std::string field;
  std::istringstream in(line);
  while (std::getline(in, field, ',')) fields.push_back(field);
  if (!line.empty() && line.back() == ',') fields.emplace_back();
  return fields;
}

}  // namespace

std::string CurveHeader(const std::vector<std::string>& columns) {
  std::string header = "step,update,final";
  for (const std::string& name : columns) header += "," + name;
  return header + "\n";
}

std::string CurveRow(const msg::EvalResult& result, const std::vector<std::string>& columns) {
  std::ostringstream out;
  out.precision(10);
  out << result.env_step() << "," << result.update() << "," << (result.final() ? 1 : 0);
  for (const std::string& name : columns) {
    const auto found = result.metrics().find(name);
    out << ",";
    if (found != result.metrics().end()) out << found->second;
  }
  out << "\n";
  return out.str();
}

Curve ReadCurve(const std::filesystem::path& path) {
  Curve curve;
  std::string text;
  {
    std::ifstream in(path, std::ios::binary);
    if (!in) return curve;
    std::ostringstream data;
    data << in.rdbuf();
    text = data.str();
  }
  const size_t complete = text.rfind('\n');
  const size_t keep = complete == std::string::npos ? 0 : complete + 1;
  if (keep < text.size()) {
    std::error_code error;
    std::filesystem::resize_file(path, keep, error);
    if (error)
      throw std::runtime_error(path.string() +
                               ": cannot cut off a partial last line: " + error.message());
    text.resize(keep);
  }
  std::istringstream lines(text);
  std::string line;
  int number = 0;
  while (std::getline(lines, line)) {
    ++number;
    const std::vector<std::string> fields = SplitCommas(line);
    const std::string where = path.string() + ":" + std::to_string(number) + ": ";
    if (number == 1) {
      if (fields.size() < 3 || fields[0] != "step" || fields[1] != "update" || fields[2] != "final")
        throw std::runtime_error(where + "not a curve header: " + line);
      curve.columns.assign(fields.begin() + 3, fields.end());
      continue;
    }
    if (fields.size() != curve.columns.size() + 3)
      throw std::runtime_error(where + std::to_string(fields.size()) + " fields, the header has " +
                               std::to_string(curve.columns.size() + 3));
    msg::EvalResult& row = curve.rows.emplace_back();
    try {
      row.set_env_step(std::stoull(fields[0]));
      row.set_update(std::stoull(fields[1]));
      row.set_final(fields[2] == "1");
      for (size_t i = 0; i < curve.columns.size(); ++i)
        if (!fields[i + 3].empty())
          (*row.mutable_metrics())[curve.columns[i]] = std::stod(fields[i + 3]);
    } catch (const std::logic_error&) {
      throw std::runtime_error(where + "not a curve row: " + line);
    }
  }
  return curve;
}

}  // namespace unthrottle::deploy
