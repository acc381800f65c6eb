// The actor's wait bookkeeping for its stats: one wait at a time, counted when it begins, its
// time added when it ends, the one in progress counted up to the time asked.

#include "actors/wait_tally.h"

#include <gtest/gtest.h>

namespace unthrottle::actors {
namespace {

using Clock = WaitTally::Clock;
using std::chrono::milliseconds;
using Wait = WaitTally::Wait;

TEST(WaitTallyTest, CountsEachWaitOnceAndItsTimeIncludingTheOneInProgress) {
  WaitTally waits;
  const Clock::time_point start{};
  waits.Begin(Wait::kCredit, start);
  waits.Begin(Wait::kCredit, start + milliseconds(100));  // still the same wait
  EXPECT_EQ(waits.count(Wait::kCredit), 1u);
  EXPECT_DOUBLE_EQ(waits.seconds(Wait::kCredit, start + milliseconds(250)), 0.25);
  waits.Begin(Wait::kWeights, start + milliseconds(500));  // ends the credit wait
  EXPECT_DOUBLE_EQ(waits.seconds(Wait::kCredit, start + milliseconds(900)), 0.5);
  EXPECT_DOUBLE_EQ(waits.seconds(Wait::kWeights, start + milliseconds(900)), 0.4);
  waits.End(start + milliseconds(1000));
  EXPECT_EQ(waits.waiting(), Wait::kNone);
  EXPECT_DOUBLE_EQ(waits.seconds(Wait::kWeights, start + milliseconds(5000)), 0.5);
  waits.Begin(Wait::kCredit, start + milliseconds(2000));
  EXPECT_EQ(waits.count(Wait::kCredit), 2u);
  EXPECT_EQ(waits.count(Wait::kWeights), 1u);
}

}  // namespace
}  // namespace unthrottle::actors
