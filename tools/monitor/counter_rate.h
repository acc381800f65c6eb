#pragma once
// The rate of a growing counter (inserted transitions, served requests, environment steps)
// over a sliding window of its recent readings.

#include <deque>
#include <optional>
#include <utility>

namespace unthrottle::monitor {

class CounterRate {
 public:
  explicit CounterRate(double window_s) : window_s_(window_s) {}

  // A reading at `time_s` (any monotonic clock, in seconds). A counter that goes down (its
  // sender restarted and counts from zero again) starts a fresh window.
  void Add(double time_s, double value);
  // Per second between the oldest reading within the window (or the last one before it) and
  // the newest; nullopt until two readings span some time.
  std::optional<double> PerSecond() const;

 private:
  double window_s_;
  std::deque<std::pair<double, double>> readings_;  // (time_s, value), oldest first
};

}  // namespace unthrottle::monitor
