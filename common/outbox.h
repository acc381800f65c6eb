#pragma once
// Messages a role publishes until their reader acknowledges them, sent again when that takes
// too long (the reader restarted and lost them). No wire: the caller passes the time, publishes
// what Take* returns and reports acknowledgments; so the rule is testable without DDS.
//
// Each message is queued (added, not sent yet) or sent (at a time). Two rules for sending
// again, chosen at construction:
// - kEach: a sent message goes out again once `resend_after` passed since it last went out
//   (the learner's evaluation snapshots: each is answered on its own).
// - kAllAfterSilence: every sent message goes out again once `resend_after` passed since the
//   last progress (Progress(): an acknowledgment, an answer) and since the last time they went
//   out again (the learner's sample requests: the replay serves them in order, so while any
//   answer comes nothing is lost).
//
// Cost: Add, Acknowledge O(log n); Take* O(n) for n messages held. Not thread-safe.

#include <chrono>
#include <map>
#include <utility>
#include <vector>

namespace unthrottle {

template <class Key, class Message>
class Outbox {
 public:
  using Clock = std::chrono::steady_clock;
  enum class Resend { kEach, kAllAfterSilence };

  Outbox(Resend rule, Clock::duration resend_after) : rule_(rule), resend_after_(resend_after) {}

  // Queues `message` under `key`, replacing a message held under it.
  void Add(const Key& key, Message message) { held_[key] = Entry{std::move(message), {}, false}; }
  // Holds `message` under `key` as sent at `now` (the caller sends it at once).
  void AddSent(const Key& key, Message message, Clock::time_point now) {
    held_[key] = Entry{std::move(message), now, true};
  }

  bool HasQueued() const {
    for (const auto& [key, entry] : held_)
      if (!entry.sent) return true;
    return false;
  }

  // The queued messages, in key order; they count as sent at `now`.
  std::vector<const Message*> TakeQueued(Clock::time_point now) {
    std::vector<const Message*> out;
    for (auto& [key, entry] : held_) {
      if (entry.sent) continue;
      entry.sent = true;
      entry.sent_at = now;
      out.push_back(&entry.message);
    }
    return out;
  }

  // The sent messages due to go out again by the rule above, in key order; they count as sent
  // at `now`. Queued messages are not among them (TakeQueued sends those).
  std::vector<const Message*> TakeDue(Clock::time_point now) {
    if (rule_ == Resend::kEach) return SendAgain(now, /*sent_by=*/now - resend_after_);
    if (now - last_progress_ < resend_after_ || now - last_resend_ < resend_after_) return {};
    return TakeAllSent(now);
  }

  // Every sent message at once (a new reader appeared, which has none of them), in key order;
  // they count as sent at `now`, and for kAllAfterSilence the next TakeDue waits
  // `resend_after` from `now`.
  std::vector<const Message*> TakeAllSent(Clock::time_point now) {
    last_resend_ = now;
    return SendAgain(now, /*sent_by=*/Clock::time_point::max());
  }

  // For kAllAfterSilence: the reader made progress at `now` (the silence starts again).
  void Progress(Clock::time_point now) { last_progress_ = now; }

  // Drops the message under `key`; false when none is held.
  bool Acknowledge(const Key& key) { return held_.erase(key) > 0; }

  bool Holds(const Key& key) const { return held_.count(key) > 0; }
  bool empty() const { return held_.empty(); }
  size_t size() const { return held_.size(); }

  // Every message held, queued or sent, in key order (what a checkpoint keeps).
  std::vector<const Message*> All() const {
    std::vector<const Message*> out;
    for (const auto& [key, entry] : held_) out.push_back(&entry.message);
    return out;
  }

 private:
  struct Entry {
    Message message;
    Clock::time_point sent_at;
    bool sent = false;
  };

  // The sent messages that last went out at or before `sent_by`, as sent again at `now`.
  std::vector<const Message*> SendAgain(Clock::time_point now, Clock::time_point sent_by) {
    std::vector<const Message*> out;
    for (auto& [key, entry] : held_) {
      if (!entry.sent || entry.sent_at > sent_by) continue;
      entry.sent_at = now;
      out.push_back(&entry.message);
    }
    return out;
  }

  const Resend rule_;
  const Clock::duration resend_after_;
  std::map<Key, Entry> held_;
  Clock::time_point last_progress_{};
  Clock::time_point last_resend_{};
};

}  // namespace unthrottle
