// The learner's watch on the replay's heartbeat over DDS, against the test publishing stats
// as the replay and the other roles do. The times handed to the watch are the test's own, so
// that a 60-s silence takes no time.

#include "learner/replay_watch.h"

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
using Clock = ReplayWatch::Clock;

constexpr Clock::duration kLostAfter = seconds(60);

msg::Stats StatsOf(const std::string& role) {
  msg::Stats stats;
  stats.set_role(role);
  return stats;
}

// The watch on the learner's participant; the roles' stats from the peer's.
struct Sides : testing::LearnerAndPeer {
  Sides() : LearnerAndPeer("replay-watch", "replay") { core.Start(start); }
  const Clock::time_point start{};
  ReplayWatch watch{learner, kLostAfter};
  wire::Publisher<msg::Stats> stats{peer, wire::kStatsTopic};
};

TEST(ReplayWatchTest, TheReplaysStatsKeepItAliveAndItsSilenceForLostAfterStopsTheRun) {
  Sides sides;
  ASSERT_TRUE(wire::WaitForMatched(sides.stats, 1, seconds(10)));
  EXPECT_FALSE(sides.watch.Lost(sides.core, sides.start + kLostAfter - milliseconds(1)));
  // Silent since the start: lost at kLostAfter, until the replay's stats come.
  const Clock::time_point heard = sides.start + kLostAfter;
  ASSERT_TRUE(sides.watch.Lost(sides.core, heard));
  sides.stats.Publish(StatsOf("replay"));
  const auto deadline = Clock::now() + seconds(10);
  while (sides.watch.Lost(sides.core, heard) && Clock::now() < deadline)
    std::this_thread::sleep_for(milliseconds(5));
  ASSERT_FALSE(sides.watch.Lost(sides.core, heard)) << "the replay's stats never came";

  EXPECT_FALSE(sides.watch.Lost(sides.core, heard + kLostAfter - milliseconds(1)));
  const std::optional<std::string> lost = sides.watch.Lost(sides.core, heard + kLostAfter);
  ASSERT_TRUE(lost);
  EXPECT_EQ(lost->rfind("learner: the replay was silent for 60 s", 0), 0u) << *lost;
}

TEST(ReplayWatchTest, TheOtherRolesStatsAreNoHeartbeatOfTheReplay) {
  Sides sides;
  ASSERT_TRUE(wire::WaitForMatched(sides.stats, 1, seconds(10)));
  for (const char* role : {"actor/0", "learner", "evaluator", "launcher"})
    sides.stats.Publish(StatsOf(role));
  // Loopback delivers in milliseconds; for half a second each call takes what came.
  const Clock::time_point at = sides.start + kLostAfter;
  const auto until = Clock::now() + milliseconds(500);
  while (Clock::now() < until) {
    ASSERT_TRUE(sides.watch.Lost(sides.core, at)) << "another role's stats counted";
    std::this_thread::sleep_for(milliseconds(5));
  }
}

}  // namespace
}  // namespace unthrottle::learner
