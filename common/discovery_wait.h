#pragma once
// A role's wait for what only a peer can bring before it goes on: a reader matched on a topic
// (the run protocol's discovery rule: a volatile reader misses what was written before it
// matched), or the first weights. Every wait of this kind does the same apart from its own
// inputs: it says in the log every kLogInterval how long it has waited, and past its timeout
// (when it has one) it gives up with an error naming the role, what it waited for and the
// topic. Without the wire: the caller's `step` looks at its endpoints.
//
// Cost: Tick O(1); one log line per kLogInterval. Not thread-safe.

#include <chrono>
#include <functional>
#include <optional>
#include <string>

namespace unthrottle {

class DiscoveryWait {
 public:
  using Clock = std::chrono::steady_clock;
  // A slow start says so twice in ten seconds; processes of one run start within seconds.
  static constexpr std::chrono::seconds kLogInterval{5};

  struct Spec {
    std::string role;     // begins the log lines and the error: "learner", "actor/0"
    std::string awaited;  // "the replay's reader", "a reader", "weights"
    std::string topic;    // where it comes: "transitions"
    // Gives up at or past this since the start; nullopt: waits until it comes or is stopped.
    std::optional<Clock::duration> timeout;
    std::string hint;  // what to check, added to the error in parentheses when not empty
  };

  // Starts waiting at `start`. Throws std::invalid_argument naming the field when role,
  // awaited or topic is empty or the timeout is not positive.
  DiscoveryWait(Spec spec, Clock::time_point start);

  // Not yet come at `now`: throws std::runtime_error "<role>: gave up waiting for <awaited>
  // on '<topic>' after <timeout> s (<hint>)" at or past the timeout; returns the log line
  // "<role>: waiting for <awaited> on '<topic>' (<waited> s)" when kLogInterval has passed
  // since the start or the previous line, else nullopt.
  std::optional<std::string> Tick(Clock::time_point now);

 private:
  const Spec spec_;
  const Clock::time_point start_;
  Clock::time_point last_line_;
};

// What one round of a wait saw.
enum class WaitStep {
  kCame,     // what it waits for is there: the wait ends, true
  kStopped,  // the role was stopped (or must cut) while waiting: the wait ends, false
  kWaiting,  // not yet: another round
};

// Runs rounds of `step` (the caller's inputs and stop check, and whether it came; it blocks
// for a bounded time of its own, a poll of a few milliseconds, so that the role stays
// responsive) until it returns kCame (true) or kStopped (false). After each kWaiting round
// the wait is ticked at the steady clock's now: its log lines go to the info log, and past
// the timeout it throws (DiscoveryWait::Tick).
bool WaitUntil(const DiscoveryWait::Spec& spec, const std::function<WaitStep()>& step);

}  // namespace unthrottle
