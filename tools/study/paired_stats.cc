#include "tools/study/paired_stats.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace unthrottle::study {
namespace {

// A spread at or below this share of the values' size is rounding, not variation.
constexpr double kRoundingSpread = 1e-12;

}  // namespace

std::pair<double, double> MeanAndStandardError(const std::vector<double>& values) {
  if (values.empty()) return {0.0, 0.0};
  double sum = 0;
  for (double v : values) sum += v;
  const double n = static_cast<double>(values.size());
  const double mean = sum / n;
  if (values.size() < 2) return {mean, 0.0};
  double squares = 0;
  for (double v : values) squares += (v - mean) * (v - mean);
  return {mean, std::sqrt(squares / (n - 1)) / std::sqrt(n)};
}

std::string_view VerdictText(Verdict verdict) {
  switch (verdict) {
    case Verdict::kNoEffect:
      return "no effect";
    case Verdict::kBypassWins:
      return "bypass wins";
    case Verdict::kBypassLoses:
      return "bypass loses";
    case Verdict::kBypassHigher:
      return "bypass higher";
    case Verdict::kBypassLower:
      return "bypass lower";
  }
  return "no effect";
}

PairedComparison ComparePaired(const std::vector<double>& baseline,
                               const std::vector<double>& bypass, Better better) {
  if (baseline.size() != bypass.size()) {
    throw std::invalid_argument("ComparePaired: " + std::to_string(baseline.size()) +
                                " baseline values but " + std::to_string(bypass.size()) +
                                " bypass values");
  }
  if (baseline.empty()) throw std::invalid_argument("ComparePaired: no pairs");
  PairedComparison c;
  c.n = static_cast<int>(baseline.size());
  for (int k = 0; k < c.n; ++k) {
    c.baseline_mean += baseline[k];
    c.bypass_mean += bypass[k];
    c.mean_diff += bypass[k] - baseline[k];
  }
  c.baseline_mean /= c.n;
  c.bypass_mean /= c.n;
  c.mean_diff /= c.n;
  if (c.n < 2) {
    c.sd_diff = std::numeric_limits<double>::quiet_NaN();
    c.t = std::numeric_limits<double>::quiet_NaN();
    return c;
  }
  double squares = 0;
  for (int k = 0; k < c.n; ++k) {
    const double deviation = bypass[k] - baseline[k] - c.mean_diff;
    squares += deviation * deviation;
  }
  c.sd_diff = std::sqrt(squares / (c.n - 1));
  // Differences that agree up to rounding (0.25 - 0.5 and 0.3 - 0.55 differ in the last bits)
  // have no spread: their t would be rounding noise blown up.
  double scale = 0;
  for (int k = 0; k < c.n; ++k)
    scale = std::max({scale, std::abs(baseline[k]), std::abs(bypass[k])});
  if (c.sd_diff <= kRoundingSpread * scale) c.sd_diff = 0;
  if (c.sd_diff > 0) {
    c.t = c.mean_diff / (c.sd_diff / std::sqrt(static_cast<double>(c.n)));
  } else {
    c.t =
        c.mean_diff == 0 ? 0 : std::copysign(std::numeric_limits<double>::infinity(), c.mean_diff);
  }
  if (!(std::abs(c.t) > kVerdictT)) return c;
  const bool higher = c.t > 0;
  switch (better) {
    case Better::kHigher:
      c.verdict = higher ? Verdict::kBypassWins : Verdict::kBypassLoses;
      break;
    case Better::kLower:
      c.verdict = higher ? Verdict::kBypassLoses : Verdict::kBypassWins;
      break;
    case Better::kNeither:
      c.verdict = higher ? Verdict::kBypassHigher : Verdict::kBypassLower;
      break;
  }
  return c;
}

}  // namespace unthrottle::study
