// The learner's side of `control` over DDS, against the test playing the launcher (it sends
// commands) and another role (it hears how the run ends).

#include "learner/control_channel.h"

#include <gtest/gtest.h>

#include <chrono>
#include <optional>
#include <string>
#include <thread>

#include "proto/wire/participant.h"
#include "proto/wire/pubsub.h"
#include "proto/wire/topics.h"
#include "tests/learner/wire_test_util.h"

namespace unthrottle::learner {
namespace {

using std::chrono::milliseconds;
using std::chrono::seconds;
using Clock = ControlChannel::Clock;

msg::Control Command(msg::Control::Command command) {
  msg::Control control;
  control.set_command(command);
  control.set_reason("test");
  return control;
}

// The channel on the learner's participant; the launcher's endpoints on the peer's.
struct Sides : testing::LearnerAndPeer {
  Sides() : LearnerAndPeer("control-channel", "launcher") {}
  ControlChannel channel{learner};
};

// Takes until `done` holds, at most 10 s; the checkpoint calls counted in `checkpoints`.
template <class Done>
bool TakeUntil(Sides& sides, int& checkpoints, Done done) {
  const auto deadline = Clock::now() + seconds(10);
  while (!done() && Clock::now() < deadline) {
    sides.channel.Take(sides.core, Clock::now(), [&] { ++checkpoints; });
    std::this_thread::sleep_for(milliseconds(5));
  }
  return done();
}

TEST(ControlChannelTest, HandsSuspendAndStopToTheCoreAndCallsBackForEachCheckpoint) {
  Sides sides;
  wire::Publisher<msg::Control> launcher(sides.peer, wire::kControlTopic);
  ASSERT_TRUE(wire::WaitForMatched(launcher, 1, seconds(10)));
  launcher.Publish(Command(msg::Control::COMMAND_CHECKPOINT));
  launcher.Publish(Command(msg::Control::COMMAND_SUSPEND));
  launcher.Publish(Command(msg::Control::COMMAND_CHECKPOINT));
  int checkpoints = 0;
  ASSERT_TRUE(TakeUntil(sides, checkpoints, [&] { return checkpoints == 2; }));
  EXPECT_TRUE(sides.core.cut_requested()) << "SUSPEND asks for the cut";
  EXPECT_FALSE(sides.core.stopped());

  // Another learner's CUT is not a command for this one; the STOP after it is.
  launcher.Publish(Command(msg::Control::COMMAND_CUT));
  launcher.Publish(Command(msg::Control::COMMAND_STOP));
  ASSERT_TRUE(TakeUntil(sides, checkpoints, [&] { return sides.core.stopped(); }));
  EXPECT_EQ(checkpoints, 2);
}

// What `role` took from `control`, at most 10 s after it matched the learner's writer.
std::optional<msg::Control> TakeAtRole(wire::Subscriber<msg::Control>& role) {
  const std::optional<wire::Received<msg::Control>> control = role.Take(seconds(10));
  if (!control) return std::nullopt;
  EXPECT_EQ(control->sender, "learner");
  return control->message;
}

TEST(ControlChannelTest, CutTellsEveryRoleTheUpdateItWasCutAfter) {
  Sides sides;
  wire::Subscriber<msg::Control> role(sides.peer, wire::kControlTopic);
  ASSERT_TRUE(wire::WaitForMatched(role, 1, seconds(10)));
  sides.channel.Cut(/*update=*/7);
  const std::optional<msg::Control> cut = TakeAtRole(role);
  ASSERT_TRUE(cut);
  EXPECT_EQ(cut->command(), msg::Control::COMMAND_CUT);
  EXPECT_EQ(cut->update(), 7u);
  EXPECT_EQ(cut->reason(), "suspended after update 7");
}

TEST(ControlChannelTest, StopTellsEveryRoleTheReason) {
  Sides sides;
  wire::Subscriber<msg::Control> role(sides.peer, wire::kControlTopic);
  ASSERT_TRUE(wire::WaitForMatched(role, 1, seconds(10)));
  sides.channel.Stop("learner: the replay was silent for 60 s");
  const std::optional<msg::Control> stop = TakeAtRole(role);
  ASSERT_TRUE(stop);
  EXPECT_EQ(stop->command(), msg::Control::COMMAND_STOP);
  EXPECT_EQ(stop->reason(), "learner: the replay was silent for 60 s");
}

}  // namespace
}  // namespace unthrottle::learner
