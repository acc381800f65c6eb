#include "tools/monitor/sparkline.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace unthrottle::monitor {
namespace {

constexpr const char* kBlocks[] = {"\u2581", "\u2582", "\u2583", "\u2584",
                                   "\u2585", "\u2586", "\u2587", "\u2588"};
constexpr int kLevels = 8;

}  // namespace

std::string Sparkline(const std::vector<double>& values, size_t width) {
  const size_t first = values.size() > width ? values.size() - width : 0;
  double low = std::numeric_limits<double>::infinity();
  double high = -low;
  for (size_t i = first; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) continue;
    low = std::min(low, values[i]);
    high = std::max(high, values[i]);
  }
  std::string line;
  for (size_t i = first; i < values.size(); ++i) {
    const double value = values[i];
    if (!std::isfinite(value)) {
      line += ' ';
      continue;
    }
    int level = kLevels / 2 - 1;
    if (high > low) {
      level = static_cast<int>(std::floor((value - low) / (high - low) * kLevels));
      level = std::clamp(level, 0, kLevels - 1);
    }
    line += kBlocks[level];
  }
  return line;
}

}  // namespace unthrottle::monitor
