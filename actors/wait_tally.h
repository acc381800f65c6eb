#pragma once
// How often and how long an actor waited for credit and for weights, for its stats: at most
// one wait is on at a time, and the one in progress counts up to the time asked. No clock of
// its own (the caller passes the time). O(1) per call; not thread-safe.

#include <chrono>
#include <cstdint>

namespace unthrottle::actors {

class WaitTally {
 public:
  using Clock = std::chrono::steady_clock;
  enum class Wait { kNone, kCredit, kWeights };

  // Ends the wait in progress (if another) and starts `wait` at `now`; nothing when `wait` is
  // on already. kNone is End.
  void Begin(Wait wait, Clock::time_point now);
  void End(Clock::time_point now);

  Wait waiting() const { return waiting_; }
  // Waits begun for credit (kCredit) or weights (kWeights).
  uint64_t count(Wait wait) const { return wait == Wait::kCredit ? credit_.count : weights_.count; }
  // Seconds spent in those waits by `now`, the one in progress included.
  double seconds(Wait wait, Clock::time_point now) const;

 private:
  struct Kind {
    uint64_t count = 0;
    double seconds = 0;
  };
  Kind& of(Wait wait) { return wait == Wait::kCredit ? credit_ : weights_; }

  Wait waiting_ = Wait::kNone;
  Clock::time_point started_;
  Kind credit_;
  Kind weights_;
};

}  // namespace unthrottle::actors
