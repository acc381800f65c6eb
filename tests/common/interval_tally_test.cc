#include "common/interval_tally.h"

#include <gtest/gtest.h>
#include <spdlog/sinks/ostream_sink.h>

#include <memory>
#include <sstream>

namespace unthrottle {
namespace {

using std::chrono::seconds;
using Clock = IntervalTally::Clock;

// Captures what spdlog's default logger writes while it lives.
class CapturedLog {
 public:
  CapturedLog() : previous_(spdlog::default_logger()) {
    auto sink = std::make_shared<spdlog::sinks::ostream_sink_mt>(text_);
    sink->set_pattern("%v");
    spdlog::set_default_logger(std::make_shared<spdlog::logger>("captured", sink));
  }
  ~CapturedLog() { spdlog::set_default_logger(previous_); }
  std::string text() const { return text_.str(); }

 private:
  std::shared_ptr<spdlog::logger> previous_;
  std::ostringstream text_;
};

TEST(IntervalTally, LogsOneLineWithTheCountsOncePerInterval) {
  CapturedLog log;
  const Clock::time_point start{};
  IntervalTally tally("actor/0", start, /*interval=*/seconds(10));
  tally.Add("resends");
  tally.Add("transitions sent again", 4);
  tally.Add("resends");
  EXPECT_FALSE(tally.LogIfDue(start + seconds(9)));
  EXPECT_EQ(log.text(), "");
  EXPECT_TRUE(tally.LogIfDue(start + seconds(10)));
  EXPECT_EQ(log.text(), "actor/0: in the last 10.0 s: 2 resends, 4 transitions sent again\n");
  // Counting starts again: a kind with nothing new is left out of the next line.
  tally.Add("transitions sent again", 1);
  EXPECT_FALSE(tally.LogIfDue(start + seconds(15)));
  EXPECT_TRUE(tally.LogIfDue(start + seconds(20)));
  EXPECT_EQ(log.text(),
            "actor/0: in the last 10.0 s: 2 resends, 4 transitions sent again\n"
            "actor/0: in the last 10.0 s: 1 transitions sent again\n");
}

TEST(IntervalTally, AnIntervalWithoutEventsLogsNothing) {
  CapturedLog log;
  const Clock::time_point start{};
  IntervalTally tally("replay", start, /*interval=*/seconds(1));
  EXPECT_FALSE(tally.LogIfDue(start + seconds(5)));
  EXPECT_EQ(log.text(), "");
}

}  // namespace
}  // namespace unthrottle
