#include "learner/control_channel.h"

#include <spdlog/spdlog.h>

#include <optional>

#include "proto/wire/error.h"
#include "proto/wire/topics.h"

namespace unthrottle::learner {

ControlChannel::ControlChannel(wire::Participant& participant)
    : out_(participant, wire::kControlTopic), in_(participant, wire::kControlTopic) {}

void ControlChannel::Take(LearnerCore& core, Clock::time_point now,
                          const std::function<void()>& checkpoint) {
  while (std::optional<wire::Received<msg::Control>> control = in_.Poll()) {
    switch (control->message.command()) {
      case msg::Control::COMMAND_STOP:
        spdlog::info("learner: STOP from {} ({})", control->sender, control->message.reason());
        core.Stop();
        break;
      case msg::Control::COMMAND_CHECKPOINT:
        checkpoint();
        break;
      case msg::Control::COMMAND_SUSPEND:
        spdlog::info("learner: SUSPEND from {} ({}): cutting the run after the next update",
                     control->sender, control->message.reason());
        core.Suspend(now, /*by_host=*/false);
        break;
      default:
        break;
    }
  }
}

void ControlChannel::Cut(uint64_t update) {
  msg::Control cut;
  cut.set_command(msg::Control::COMMAND_CUT);
  cut.set_reason("suspended after update " + std::to_string(update));
  cut.set_update(update);
  out_.Publish(cut);
  if (!out_.WaitForAcknowledgments(kAckWait))
    spdlog::warn("learner: not every role acknowledged the cut within {} s", kAckWait.count());
}

void ControlChannel::Stop(const std::string& reason) {
  msg::Control stop;
  stop.set_command(msg::Control::COMMAND_STOP);
  stop.set_reason(reason);
  try {
    out_.Publish(stop);
    out_.WaitForAcknowledgments(kAckWait);
  } catch (const wire::WireError& error) {
    spdlog::warn("learner: STOP not published: {}", error.what());
  }
}

}  // namespace unthrottle::learner
