#include "tools/monitor/run_snapshot.h"

namespace unthrottle::monitor {

RoleKind KindOfSender(const std::string& sender) {
  if (sender == "replay") return RoleKind::kReplay;
  if (sender == "learner") return RoleKind::kLearner;
  if (sender == "evaluator") return RoleKind::kEvaluator;
  if (sender.rfind("actor/", 0) == 0 && sender.size() > 6 && sender.size() <= 15 &&
      sender.find_first_not_of("0123456789", 6) == std::string::npos)
    return RoleKind::kActor;
  return RoleKind::kOther;
}

const char* LivenessName(Liveness liveness) {
  switch (liveness) {
    case Liveness::kUp:
      return "up";
    case Liveness::kLost:
      return "LOST";
    case Liveness::kStopped:
      return "stopped";
    case Liveness::kWaiting:
      return "waiting";
    case Liveness::kMissing:
      return "missing";
  }
  return "?";
}

const RoleView* RunSnapshot::Role(const std::string& sender) const {
  for (const RoleView& role : roles)
    if (role.sender == sender) return &role;
  return nullptr;
}

bool RunSnapshot::Healthy() const {
  if (finished) return true;
  for (const RoleView& role : roles)
    if (role.kind != RoleKind::kOther && role.liveness != Liveness::kUp) return false;
  return true;
}

}  // namespace unthrottle::monitor
