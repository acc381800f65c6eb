#include "actors/wait_tally.h"

#include "common/seconds.h"

namespace unthrottle::actors {

void WaitTally::Begin(Wait wait, Clock::time_point now) {
  if (waiting_ == wait) return;
  End(now);
  if (wait == Wait::kNone) return;
  waiting_ = wait;
  started_ = now;
  ++of(wait).count;
}

void WaitTally::End(Clock::time_point now) {
  if (waiting_ == Wait::kNone) return;
  of(waiting_).seconds += Seconds(now - started_);
  waiting_ = Wait::kNone;
}

double WaitTally::seconds(Wait wait, Clock::time_point now) const {
  const Kind& kind = wait == Wait::kCredit ? credit_ : weights_;
  return kind.seconds + (waiting_ == wait && wait != Wait::kNone ? Seconds(now - started_) : 0.0);
}

}  // namespace unthrottle::actors
