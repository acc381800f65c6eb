#pragma once
// A run's learning curve, <run_dir>/curve.csv: one header line "step,update,final,<metric>..."
// (metric names sorted, fixed by the first result) and one line per evaluation, in the order
// evaluated. Numbers are written with 10 significant digits, so equal results give equal
// bytes. The evaluator appends to it; a resumed or restarted evaluator reads it back to go
// on where it stopped.

#include <filesystem>
#include <string>
#include <vector>

#include "unthrottle/messages.pb.h"

namespace unthrottle::deploy {

struct Curve {
  std::vector<std::string> columns;   // metric names, as in the header
  std::vector<msg::EvalResult> rows;  // metrics to 10 significant digits; episodes unset
};

// The header line for `columns`, with its newline.
std::string CurveHeader(const std::vector<std::string>& columns);
// One row of `result` for `columns`, with its newline; a metric the result lacks is empty.
std::string CurveRow(const msg::EvalResult& result, const std::vector<std::string>& columns);

// Reads the curve; an empty Curve when the file is missing. A last line without its newline
// (a write cut short) is cut off the file first. Throws std::runtime_error naming the file and
// line when a line does not parse.
Curve ReadCurve(const std::filesystem::path& path);

}  // namespace unthrottle::deploy
