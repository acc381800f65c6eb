#include "common/discovery_wait.h"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>
#include <thread>

namespace unthrottle {
namespace {

using std::chrono::milliseconds;
using std::chrono::seconds;
using Clock = DiscoveryWait::Clock;

DiscoveryWait::Spec ReplayReader(std::optional<Clock::duration> timeout) {
  return {/*role=*/"actor/0", /*awaited=*/"the replay's reader", /*topic=*/"transitions", timeout,
          /*hint=*/"is the replay running?"};
}

std::string ErrorAt(DiscoveryWait& wait, Clock::time_point now) {
  try {
    wait.Tick(now);
  } catch (const std::runtime_error& error) {
    return error.what();
  }
  return "";
}

TEST(DiscoveryWait, SaysHowLongItHasWaitedOncePerLogInterval) {
  const Clock::time_point start{};
  DiscoveryWait wait(ReplayReader(seconds(60)), start);
  EXPECT_EQ(wait.Tick(start), std::nullopt);
  EXPECT_EQ(wait.Tick(start + seconds(4)), std::nullopt);
  EXPECT_EQ(wait.Tick(start + seconds(5)),
            "actor/0: waiting for the replay's reader on 'transitions' (5 s)");
  EXPECT_EQ(wait.Tick(start + seconds(9)), std::nullopt) << "4 s after the previous line";
  EXPECT_EQ(wait.Tick(start + milliseconds(11400)),
            "actor/0: waiting for the replay's reader on 'transitions' (11 s)");
}

TEST(DiscoveryWait, GivesUpExactlyAtItsTimeoutNamingRoleAwaitedTopicAndHint) {
  const Clock::time_point start{};
  DiscoveryWait wait(ReplayReader(seconds(60)), start);
  EXPECT_EQ(ErrorAt(wait, start + seconds(60) - milliseconds(1)), "");
  EXPECT_EQ(ErrorAt(wait, start + seconds(60)),
            "actor/0: gave up waiting for the replay's reader on 'transitions' after 60 s (is "
            "the replay running?)");
}

TEST(DiscoveryWait, LeavesTheParenthesesOutWithoutAHint) {
  const Clock::time_point start{};
  DiscoveryWait wait({"learner", "a reader", "sample_requests", seconds(2), ""}, start);
  EXPECT_EQ(ErrorAt(wait, start + seconds(3)),
            "learner: gave up waiting for a reader on 'sample_requests' after 2 s");
}

TEST(DiscoveryWait, WithoutATimeoutNeverGivesUp) {
  const Clock::time_point start{};
  DiscoveryWait wait({"actor/3", "weights", "weights", std::nullopt, ""}, start);
  EXPECT_EQ(ErrorAt(wait, start + seconds(3600)), "");
}

TEST(DiscoveryWait, RejectsAnEmptyNameOrATimeoutThatIsNotPositive) {
  const Clock::time_point start{};
  auto error_of = [&](DiscoveryWait::Spec spec) -> std::string {
    try {
      DiscoveryWait wait(std::move(spec), start);
    } catch (const std::invalid_argument& error) {
      return error.what();
    }
    return "";
  };
  DiscoveryWait::Spec spec = ReplayReader(seconds(1));
  spec.role.clear();
  EXPECT_EQ(error_of(spec), "DiscoveryWait: empty role");
  spec = ReplayReader(seconds(1));
  spec.awaited.clear();
  EXPECT_EQ(error_of(spec), "DiscoveryWait: empty awaited");
  spec = ReplayReader(seconds(1));
  spec.topic.clear();
  EXPECT_EQ(error_of(spec), "DiscoveryWait: empty topic");
  EXPECT_EQ(error_of(ReplayReader(seconds(0))),
            "DiscoveryWait: actor/0 waiting for the replay's reader on 'transitions': the "
            "timeout must be positive (got 0 s)");
  EXPECT_NE(error_of(ReplayReader(seconds(-1))).find("must be positive (got -1 s)"),
            std::string::npos);
}

TEST(WaitUntil, ReturnsTrueWhenItCameAndFalseWhenStoppedAfterAsManyRoundsAsItTook) {
  int rounds = 0;
  EXPECT_TRUE(WaitUntil(ReplayReader(seconds(60)),
                        [&] { return ++rounds < 3 ? WaitStep::kWaiting : WaitStep::kCame; }));
  EXPECT_EQ(rounds, 3);
  rounds = 0;
  EXPECT_FALSE(WaitUntil(ReplayReader(std::nullopt),
                         [&] { return ++rounds < 4 ? WaitStep::kWaiting : WaitStep::kStopped; }));
  EXPECT_EQ(rounds, 4);
}

TEST(WaitUntil, ThrowsOncePastItsTimeoutOnTheSteadyClock) {
  const Clock::time_point start = Clock::now();
  int rounds = 0;
  try {
    WaitUntil(ReplayReader(milliseconds(30)), [&] {
      ++rounds;
      std::this_thread::sleep_for(milliseconds(1));  // a caller's poll
      return WaitStep::kWaiting;
    });
    ADD_FAILURE() << "returned";
  } catch (const std::runtime_error& error) {
    EXPECT_EQ(std::string(error.what()).rfind("actor/0: gave up waiting for", 0), 0u)
        << error.what();
  }
  EXPECT_GE(Clock::now() - start, milliseconds(30));
  EXPECT_GT(rounds, 1);
}

}  // namespace
}  // namespace unthrottle
