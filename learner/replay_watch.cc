#include "learner/replay_watch.h"

#include "common/role_name.h"
#include "proto/wire/topics.h"

namespace unthrottle::learner {

ReplayWatch::ReplayWatch(wire::Participant& participant, Clock::duration lost_after)
    : lost_after_(lost_after),
      stats_(participant, wire::kStatsTopic, wire::ReaderKind::kObserver) {}

std::optional<std::string> ReplayWatch::Lost(LearnerCore& core, Clock::time_point now) {
  const std::string replay = RoleName::Replay().str();
  while (std::optional<wire::Received<msg::Stats>> stats = stats_.Poll())
    if (stats->message.role() == replay) core.HeardFromReplay(now);
  return core.ReplayLost(now, lost_after_);
}

}  // namespace unthrottle::learner
