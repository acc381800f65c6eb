#include "tools/monitor/counter_rate.h"

namespace unthrottle::monitor {

void CounterRate::Add(double time_s, double value) {
  if (!readings_.empty() && value < readings_.back().second) readings_.clear();
  readings_.emplace_back(time_s, value);
  // Keeps one reading at or before the window's start, so the rate spans the whole window.
  while (readings_.size() > 2 && readings_[1].first <= time_s - window_s_) readings_.pop_front();
}

std::optional<double> CounterRate::PerSecond() const {
  if (readings_.size() < 2) return std::nullopt;
  const double span = readings_.back().first - readings_.front().first;
  if (span <= 0) return std::nullopt;
  return (readings_.back().second - readings_.front().second) / span;
}

}  // namespace unthrottle::monitor
