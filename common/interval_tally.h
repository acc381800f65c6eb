#pragma once
// Expected events that happen in bursts (batches sent again, repeats refused) logged as one
// line per interval with their counts, instead of one warning each: a run under load resends
// all the time and must not drown its log. The counts themselves go on `stats` (the caller's
// totals); this only says, at most once per `interval`, what happened since the last line.
//
// Cost: Add and LogIfDue O(k) for k kinds of event (a handful). Not thread-safe.

#include <spdlog/spdlog.h>

#include <chrono>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "common/seconds.h"

namespace unthrottle {

class IntervalTally {
 public:
  using Clock = std::chrono::steady_clock;
  // The roles' interval: a resend every 5 s under load is two lines a minute, not twelve.
  static constexpr std::chrono::seconds kInterval{30};

  // `who` starts each line ("actor/0", "replay").
  IntervalTally(std::string who, Clock::time_point now, Clock::duration interval = kInterval)
      : who_(std::move(who)), interval_(interval), since_(now) {}

  // Counts `n` events described as `what` ("transitions sent again"), kept in order of first use.
  void Add(const std::string& what, uint64_t n = 1) {
    for (auto& [name, count] : counts_) {
      if (name == what) {
        count += n;
        return;
      }
    }
    counts_.emplace_back(what, n);
  }

  // Once `interval` has passed since the last line (or the start) and anything was counted:
  // logs "<who>: in the last 10.2 s: 4 transitions sent again, 2 resends" at info level and
  // starts counting again. Returns whether it logged.
  bool LogIfDue(Clock::time_point now) {
    if (now - since_ < interval_) return false;
    bool any = false;
    std::string line;
    for (auto& [name, count] : counts_) {
      if (count == 0) continue;
      line += (any ? ", " : "") + std::to_string(count) + " " + name;
      any = true;
      count = 0;
    }
    if (any) spdlog::info("{}: in the last {:.1f} s: {}", who_, Seconds(now - since_), line);
    since_ = now;
    return any;
  }

 private:
  const std::string who_;
  const Clock::duration interval_;
  Clock::time_point since_;
  std::vector<std::pair<std::string, uint64_t>> counts_;
};

}  // namespace unthrottle
