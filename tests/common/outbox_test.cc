#include "common/outbox.h"

#include <gtest/gtest.h>

#include <chrono>
#include <string>
#include <vector>

namespace unthrottle {
namespace {

using Box = Outbox<int, std::string>;
using std::chrono::seconds;

std::vector<std::string> Texts(const std::vector<const std::string*>& messages) {
  std::vector<std::string> texts;
  for (const std::string* message : messages) texts.push_back(*message);
  return texts;
}

TEST(OutboxTest, QueuedMessagesGoOutOnceInKeyOrder) {
  Box box(Box::Resend::kEach, seconds(5));
  box.Add(2, "two");
  box.Add(1, "one");
  EXPECT_TRUE(box.HasQueued());
  EXPECT_EQ(Texts(box.TakeQueued({})), (std::vector<std::string>{"one", "two"}));
  EXPECT_FALSE(box.HasQueued());
  EXPECT_TRUE(box.TakeQueued({}).empty());
  EXPECT_EQ(box.size(), 2u) << "sent is not acknowledged";
}

TEST(OutboxTest, EachMessageGoesOutAgainResendAfterItsLastSendUntilAcknowledged) {
  Box box(Box::Resend::kEach, seconds(5));
  const Box::Clock::time_point start{};
  box.Add(1, "one");
  box.TakeQueued(start);
  box.AddSent(2, "two", start + seconds(3));
  box.Add(3, "three");  // queued: TakeDue leaves it to TakeQueued
  EXPECT_TRUE(box.TakeDue(start + seconds(4)).empty());
  EXPECT_EQ(Texts(box.TakeDue(start + seconds(5))), (std::vector<std::string>{"one"}));
  EXPECT_EQ(Texts(box.TakeDue(start + seconds(8))), (std::vector<std::string>{"two"}));
  EXPECT_TRUE(box.Acknowledge(1));
  EXPECT_FALSE(box.Acknowledge(1));
  EXPECT_TRUE(box.TakeDue(start + seconds(12)).empty()) << "two went out again at 8";
  EXPECT_EQ(Texts(box.All()), (std::vector<std::string>{"two", "three"}));
}

TEST(OutboxTest, AfterSilenceEverySentMessageGoesOutAgainAtOnce) {
  Box box(Box::Resend::kAllAfterSilence, seconds(5));
  const Box::Clock::time_point start{};
  box.Progress(start);
  box.AddSent(1, "one", start);
  box.AddSent(2, "two", start + seconds(4));
  box.Progress(start + seconds(2));
  EXPECT_TRUE(box.TakeDue(start + seconds(6)).empty());
  EXPECT_EQ(Texts(box.TakeDue(start + seconds(7))), (std::vector<std::string>{"one", "two"}));
  EXPECT_TRUE(box.TakeDue(start + seconds(11)).empty()) << "sent again 4 s ago";
  EXPECT_EQ(box.TakeDue(start + seconds(12)).size(), 2u);
}

TEST(OutboxTest, TakeAllSentSendsEverySentMessageAtOnceAndRestartsTheSilence) {
  Box box(Box::Resend::kAllAfterSilence, seconds(5));
  const Box::Clock::time_point start{};
  box.Progress(start);
  box.AddSent(2, "two", start + seconds(1));
  box.AddSent(1, "one", start + seconds(1));
  box.Add(3, "three");  // queued: not sent yet, so not sent again
  EXPECT_EQ(Texts(box.TakeAllSent(start + seconds(2))), (std::vector<std::string>{"one", "two"}))
      << "no silence needed";
  EXPECT_TRUE(box.HasQueued());
  EXPECT_TRUE(box.TakeDue(start + seconds(6)).empty()) << "the silence counts from the resend";
  EXPECT_EQ(box.TakeDue(start + seconds(7)).size(), 2u);
  EXPECT_TRUE(box.Acknowledge(1));
  EXPECT_EQ(Texts(box.TakeAllSent(start + seconds(8))), (std::vector<std::string>{"two"}));
}

TEST(OutboxTest, TakeAllSentOfAnEachOutboxRestartsEveryMessagesWait) {
  Box box(Box::Resend::kEach, seconds(5));
  const Box::Clock::time_point start{};
  box.AddSent(1, "one", start);
  box.AddSent(2, "two", start + seconds(4));
  EXPECT_EQ(box.TakeAllSent(start + seconds(4)).size(), 2u);
  EXPECT_TRUE(box.TakeDue(start + seconds(8)).empty()) << "each went out again at 4";
  EXPECT_EQ(Texts(box.TakeDue(start + seconds(9))), (std::vector<std::string>{"one", "two"}));
}

}  // namespace
}  // namespace unthrottle
