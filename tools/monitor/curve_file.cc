#include "tools/monitor/curve_file.h"

#include <cstdlib>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>

namespace unthrottle::monitor {
namespace {

std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> cells;
  std::stringstream stream(line);
  for (std::string cell; std::getline(stream, cell, ',');) cells.push_back(cell);
  if (!line.empty() && line.back() == ',') cells.emplace_back();
  return cells;
}

std::optional<double> ParseNumber(const std::string& text) {
  if (text.empty()) return std::nullopt;
  char* end = nullptr;
  const double value = std::strtod(text.c_str(), &end);
  if (end != text.c_str() + text.size()) return std::nullopt;
  return value;
}

}  // namespace

std::vector<msg::EvalResult> ReadCurveFile(const std::filesystem::path& run_dir) {
  std::vector<msg::EvalResult> curve;
  std::ifstream in(run_dir / "curve.csv");
  std::string line;
  if (!in || !std::getline(in, line)) return curve;
  const std::vector<std::string> header = SplitCsv(line);
  if (header.size() < 3 || header[0] != "step" || header[1] != "update" || header[2] != "final")
    return curve;
  while (std::getline(in, line)) {
    const std::vector<std::string> cells = SplitCsv(line);
    if (cells.size() != header.size()) continue;
    const auto step = ParseNumber(cells[0]), update = ParseNumber(cells[1]),
               final = ParseNumber(cells[2]);
    if (!step || !update || !final || *step < 0 || *update < 0) continue;
    msg::EvalResult result;
    result.set_env_step(static_cast<uint64_t>(*step));
    result.set_update(static_cast<uint64_t>(*update));
    result.set_final(*final != 0);
    for (size_t column = 3; column < cells.size(); ++column)
      if (const auto value = ParseNumber(cells[column]))
        (*result.mutable_metrics())[header[column]] = *value;
    curve.push_back(std::move(result));
  }
  return curve;
}

}  // namespace unthrottle::monitor
