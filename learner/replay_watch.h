#pragma once
// Whether the replay is alive, as the learner hears it (learner_service.h, "the replay
// lost"): by its sample batches (LearnerCore::Receive) and by its stats on `stats`, which it
// publishes about once a second from its start, also while it waits. This unit reads `stats`
// as an observer (it never slows a writer; a stats message dropped now and then changes
// nothing), tells the core when the replay's arrive (the other roles' are not its heartbeat)
// and asks the core whether the silence has lasted lost_after (LearnerCore::ReplayLost,
// tested without DDS).
//
// Cost: Lost O(stats taken), without blocking. Not thread-safe.

#include <chrono>
#include <optional>
#include <string>

#include "learner/learner_core.h"
#include "proto/wire/participant.h"
#include "proto/wire/pubsub.h"
#include "unthrottle/messages.pb.h"

namespace unthrottle::learner {

class ReplayWatch {
 public:
  using Clock = std::chrono::steady_clock;

  // The reader on `participant`; `lost_after`: dds.replay_learner_lost_after_s
  // (LearnerServiceOptions::replay_lost_after). Throws WireError when the reader fails.
  ReplayWatch(wire::Participant& participant, Clock::duration lost_after);

  // Takes the stats that arrived as heard at `now`; then why the run stops when the replay is
  // lost at `now` (LearnerCore::ReplayLost's message), else nullopt.
  std::optional<std::string> Lost(LearnerCore& core, Clock::time_point now);

 private:
  const Clock::duration lost_after_;
  wire::Subscriber<msg::Stats> stats_;
};

}  // namespace unthrottle::learner
