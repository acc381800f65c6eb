#include "tools/study/calibration.h"

#include <fmt/format.h>

namespace unthrottle::study {

std::string FormatCalibrationTable(const std::vector<actors::CalibrationPoint>& table) {
  std::string text =
      "Reference: the time-optimal switching law under a thrust cap, on the 44-start grid\n"
      "    cap    return\n";
  for (const actors::CalibrationPoint& row : table) {
    text += fmt::format("  {:5.2f}  {:8.2f}\n", row.cap, row.ret);
  }
  return text;
}

int RunCalibrate(std::ostream& out) {
  out << FormatCalibrationTable(actors::CalibrationTable());
  return 0;
}

}  // namespace unthrottle::study
