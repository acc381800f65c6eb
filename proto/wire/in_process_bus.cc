#include "proto/wire/in_process_bus.h"

#include <atomic>
#include <utility>

namespace unthrottle::wire {
namespace {

size_t Capacity(const TopicSpec& topic, ReaderKind kind) {
  if (kind == ReaderKind::kObserver) return kObserverDepth;
  if (topic.kind == TopicKind::kLatestState) return 1;
  return topic.max_samples > 0 ? static_cast<size_t>(topic.max_samples) : 1;
}

}  // namespace

InProcessHistory::InProcessHistory(const TopicSpec& topic, ReaderKind kind)
    : capacity_(Capacity(topic, kind)),
      blocks_(kind == ReaderKind::kMember && topic.kind == TopicKind::kData) {}

void InProcessHistory::AttachGuard(dds_entity_t guard) {
  MutexLock lock(mutex_);
  guard_ = guard;
  SetTriggered(!samples_.empty());
}

// Cyclone's guard condition takes its own lock only, and never calls back: safe under ours.
// It stays under ours so that it always agrees with the history (set after the take that
// emptied it, it would wake a WaitSet for nothing until the next sample).
void InProcessHistory::SetTriggered(bool triggered) {
  if (guard_ != 0) dds_set_guardcondition(guard_, triggered);
}

InProcessHistory::Push InProcessHistory::Add(InProcessSample sample, bool may_block,
                                             std::chrono::steady_clock::time_point deadline,
                                             bool& blocked) {
  InProcessSample superseded;  // freed after the lock is released
  bool wake = false;
  {
    MutexLock lock(mutex_);
    blocked = false;
    if (samples_.size() >= capacity_ && blocks_ && may_block) {
      blocked = true;
      ++waiting_writers_;
      while (samples_.size() >= capacity_ && !closed_) {
        if (!has_room_.WaitUntil(mutex_, deadline) && samples_.size() >= capacity_ && !closed_) {
          --waiting_writers_;
          return Push::kTimedOut;
        }
      }
      --waiting_writers_;
    }
    if (closed_) return Push::kClosed;
    while (samples_.size() >= capacity_) {
      superseded = std::move(samples_.front());
      samples_.pop_front();
    }
    samples_.push_back(std::move(sample));
    if (samples_.size() == 1) {
      SetTriggered(true);
      wake = waiting_readers_ > 0;
    }
  }
  // After the unlock: the woken reader finds the mutex free instead of blocking on it again.
  if (wake) has_sample_.Signal();
  return Push::kDelivered;
}

InProcessSample InProcessHistory::Take(std::chrono::steady_clock::time_point deadline) {
  InProcessSample sample;
  bool wake = false;
  {
    MutexLock lock(mutex_);
    while (samples_.empty()) {
      // A poll (the roles' loops poll every reader in turn) returns without a system call.
      if (std::chrono::steady_clock::now() >= deadline) return nullptr;
      ++waiting_readers_;
      has_sample_.WaitUntil(mutex_, deadline);
      --waiting_readers_;
    }
    sample = std::move(samples_.front());
    samples_.pop_front();
    if (samples_.empty()) SetTriggered(false);
    wake = waiting_writers_ > 0;
  }
  if (wake) has_room_.SignalAll();
  return sample;
}

void InProcessHistory::Close() {
  MutexLock lock(mutex_);
  closed_ = true;
  samples_.clear();
  has_room_.SignalAll();
}

uint64_t InProcessTopic::AddWriter() {
  // Unique in the process, so that a reader's per-writer records never confuse two writers.
  static std::atomic<uint64_t> next_writer{1};
  const uint64_t writer = next_writer.fetch_add(1, std::memory_order_relaxed);
  MutexLock lock(mutex_);
  ++writers_;
  return writer;
}

void InProcessTopic::RemoveWriter(uint64_t writer) {
  MutexLock lock(mutex_);
  --writers_;
  kept_.erase(writer);
}

void InProcessTopic::AddReader(std::shared_ptr<InProcessHistory> history, bool late_joiner) {
  MutexLock lock(mutex_);
  if (late_joiner) {
    bool blocked = false;
    for (const auto& [writer, sample] : kept_)
      history->Add(sample, /*may_block=*/false, std::chrono::steady_clock::now(), blocked);
  }
  auto readers = std::make_shared<Readers>(*readers_);
  readers->push_back(std::move(history));
  readers_ = std::move(readers);
}

void InProcessTopic::RemoveReader(const InProcessHistory* history) {
  MutexLock lock(mutex_);
  auto readers = std::make_shared<Readers>();
  for (const auto& reader : *readers_)
    if (reader.get() != history) readers->push_back(reader);
  readers_ = std::move(readers);
}

std::shared_ptr<const InProcessTopic::Readers> InProcessTopic::Route(const InProcessSample& sample,
                                                                     bool keep) {
  MutexLock lock(mutex_);
  if (keep) kept_[sample->writer] = sample;
  return readers_;
}

int InProcessTopic::readers() const {
  MutexLock lock(mutex_);
  return static_cast<int>(readers_->size());
}

int InProcessTopic::writers() const {
  MutexLock lock(mutex_);
  return writers_;
}

std::shared_ptr<InProcessBus> InProcessBus::Of(const std::string& run_id) {
  struct Registry {
    Mutex mutex;
    std::map<std::string, std::weak_ptr<InProcessBus>> buses UNTHROTTLE_GUARDED_BY(mutex);
  };
  static Registry* registry = new Registry;  // outlives static destructors
  MutexLock lock(registry->mutex);
  std::weak_ptr<InProcessBus>& entry = registry->buses[run_id];
  std::shared_ptr<InProcessBus> bus = entry.lock();
  if (bus) return bus;
  for (auto it = registry->buses.begin(); it != registry->buses.end();)
    it = it->second.expired() && it->first != run_id ? registry->buses.erase(it) : std::next(it);
  bus = std::make_shared<InProcessBus>();
  entry = bus;
  return bus;
}

InProcessTopic& InProcessBus::Topic(const std::string& name) {
  MutexLock lock(mutex_);
  std::unique_ptr<InProcessTopic>& topic = topics_[name];
  if (!topic) topic = std::make_unique<InProcessTopic>();
  return *topic;
}

}  // namespace unthrottle::wire
