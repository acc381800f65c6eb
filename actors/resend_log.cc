#include "actors/resend_log.h"

#include <stdexcept>

namespace unthrottle::actors {

void ResendLog::Add(const msg::TransitionBatch& batch, uint64_t sent_after) {
  if (sent_after < sent_ + batch.count()) {
    throw std::invalid_argument("ResendLog::Add: " + std::to_string(batch.count()) +
                                " transitions ending at " + std::to_string(sent_after) +
                                " overlap the " + std::to_string(sent_) + " logged");
  }
  Entry entry{sent_after - batch.count(), sent_after, batch.SerializeAsString()};
  bytes_ += sizeof(Entry) + entry.bytes.size();
  entries_.push_back(std::move(entry));
  sent_ = sent_after;
}

void ResendLog::Acknowledge(uint64_t inserted, uint64_t persisted) {
  acknowledged_ = std::max(acknowledged_, inserted);
  while (!entries_.empty() && (entries_.front().end <= persisted ||
                               (bytes_ > max_bytes_ && entries_.front().end <= acknowledged_))) {
    bytes_ -= sizeof(Entry) + entries_.front().bytes.size();
    entries_.pop_front();
  }
}

std::optional<std::vector<msg::TransitionBatch>> ResendLog::After(uint64_t have) const {
  std::vector<msg::TransitionBatch> batches;
  if (have == sent_) return batches;
  size_t i = 0;
  while (i < entries_.size() && entries_[i].first < have) ++i;
  if (i == entries_.size() || entries_[i].first != have) return std::nullopt;
  for (; i < entries_.size(); ++i) {
    msg::TransitionBatch& batch = batches.emplace_back();
    if (!batch.ParseFromString(entries_[i].bytes))
      throw std::logic_error("ResendLog: a logged batch does not parse");
  }
  return batches;
}

std::vector<std::pair<uint64_t, msg::TransitionBatch>> ResendLog::Unacknowledged() const {
  std::vector<std::pair<uint64_t, msg::TransitionBatch>> batches;
  for (const Entry& entry : entries_) {
    if (entry.end <= acknowledged_) continue;
    auto& [sent_after, batch] = batches.emplace_back();
    sent_after = entry.end;
    if (!batch.ParseFromString(entry.bytes))
      throw std::logic_error("ResendLog: a logged batch does not parse");
  }
  return batches;
}

void ResendLog::Reset(uint64_t sent) {
  entries_.clear();
  bytes_ = 0;
  acknowledged_ = sent;
  sent_ = sent;
}

}  // namespace unthrottle::actors
