#pragma once
// The learner's side of `control` (learner_service.h): takes the commands for it and tells
// every role how the run ends. STOP ends the learner (LearnerCore::Stop), SUSPEND asks for the
// cut after the next update (LearnerCore::Suspend), CHECKPOINT writes one at once (the
// caller's); the learner answers with CUT{update k} once the run is cut, or with STOP{reason}
// when it cannot go on (the replay lost). What follows a command is LearnerCore's (tested
// without DDS); this unit holds the two endpoints.
//
// Cost: Take O(commands taken), without blocking; Cut and Stop publish one message and wait
// at most kAckWait. Not thread-safe.

#include <chrono>
#include <cstdint>
#include <functional>
#include <string>

#include "learner/learner_core.h"
#include "proto/wire/participant.h"
#include "proto/wire/pubsub.h"
#include "unthrottle/messages.pb.h"

namespace unthrottle::learner {

class ControlChannel {
 public:
  using Clock = std::chrono::steady_clock;
  // How long Cut and Stop wait for every role to take the message: the roles poll `control`
  // every few milliseconds, so a role that has not taken it in 5 s is gone or stuck.
  static constexpr std::chrono::seconds kAckWait{5};

  // The endpoints on `participant`. Throws WireError when one fails.
  explicit ControlChannel(wire::Participant& participant);

  // Hands the commands that arrived to `core` at `now` (STOP: Stop; SUSPEND: Suspend, not by
  // the host), logging who sent them and why, and calls `checkpoint` for each CHECKPOINT.
  // Other commands (the learner's own CUT and STOP) are not for it.
  void Take(LearnerCore& core, Clock::time_point now, const std::function<void()>& checkpoint);
  // Tells every role the run is cut after `update` (Control CUT{update}) and waits for them
  // at most kAckWait; a role that has not taken it by then is warned about in the log. Throws
  // WireError when the publish fails.
  void Cut(uint64_t update);
  // Tells every role the run stops for `reason` (Control STOP{reason}) and waits for them at
  // most kAckWait. A wire failure is logged, not thrown: the caller ends the run for `reason`
  // whatever happens to the message.
  void Stop(const std::string& reason);

 private:
  wire::Publisher<msg::Control> out_;
  wire::Subscriber<msg::Control> in_;
};

}  // namespace unthrottle::learner
