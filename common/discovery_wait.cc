#include "common/discovery_wait.h"

#include <spdlog/fmt/fmt.h>
#include <spdlog/spdlog.h>

#include <stdexcept>
#include <utility>

#include "common/seconds.h"

namespace unthrottle {

DiscoveryWait::DiscoveryWait(Spec spec, Clock::time_point start)
    : spec_(std::move(spec)), start_(start), last_line_(start) {
  const char* empty = spec_.role.empty()      ? "role"
                      : spec_.awaited.empty() ? "awaited"
                      : spec_.topic.empty()   ? "topic"
                                              : nullptr;
  if (empty) throw std::invalid_argument(std::string("DiscoveryWait: empty ") + empty);
  if (spec_.timeout && *spec_.timeout <= Clock::duration::zero())
    throw std::invalid_argument(
        fmt::format("DiscoveryWait: {} waiting for {} on '{}': the timeout must be positive (got "
                    "{} s)",
                    spec_.role, spec_.awaited, spec_.topic, Seconds(*spec_.timeout)));
}

std::optional<std::string> DiscoveryWait::Tick(Clock::time_point now) {
  if (spec_.timeout && now - start_ >= *spec_.timeout) {
    throw std::runtime_error(fmt::format(
        "{}: gave up waiting for {} on '{}' after {:.0f} s{}", spec_.role, spec_.awaited,
        spec_.topic, Seconds(*spec_.timeout), spec_.hint.empty() ? "" : " (" + spec_.hint + ")"));
  }
  if (now - last_line_ < kLogInterval) return std::nullopt;
  last_line_ = now;
  return fmt::format("{}: waiting for {} on '{}' ({:.0f} s)", spec_.role, spec_.awaited,
                     spec_.topic, Seconds(now - start_));
}

bool WaitUntil(const DiscoveryWait::Spec& spec, const std::function<WaitStep()>& step) {
  DiscoveryWait wait(spec, DiscoveryWait::Clock::now());
  for (;;) {
    switch (step()) {
      case WaitStep::kCame:
        return true;
      case WaitStep::kStopped:
        return false;
      case WaitStep::kWaiting:
        if (std::optional<std::string> line = wait.Tick(DiscoveryWait::Clock::now()))
          spdlog::info("{}", *line);
        break;
    }
  }
}

}  // namespace unthrottle
