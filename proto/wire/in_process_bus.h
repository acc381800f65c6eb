#pragma once
// The in-process transport: envelopes handed from writer to readers inside this process,
// without DDS, for the topics a participant names in ParticipantOptions::in_process_topics.
// Every participant of one run id in the process that names a topic shares that topic's
// bus, and only with each other: an endpoint of the same topic on DDS (another process, or a
// participant here that does not name it) never meets them.
//
// RawWriter and RawReader (raw_endpoint.h) sit on top (through bus_endpoint.cc) and keep the wire's
// promises on it: sequence numbers, gaps, rejection counts and hop times are theirs. What the bus
// itself promises, per topic (TopicSpec), so that the roles see what they see on DDS:
// - Reliable, in order per writer; a write reaches every reader matched when it starts.
// - Matching is immediate: a reader counts among a writer's matched readers from its
//   construction to its destruction, and the other way round (no discovery delay).
// - kData member readers hold at most `max_samples`; a writer blocks while one is full, at
//   most `max_blocking`, then fails. As with Cyclone's local delivery this holds for a
//   keep-last writer (writer_depth > 0) too: only a remote reader cannot hold one back, and
//   the bus has none.
// - kLatestState member readers hold the newest sample only (older ones are superseded);
//   the topic keeps each live writer's newest sample for readers that join later
//   (transient-local: it goes with its writer).
// - Observer readers hold the newest kObserverDepth samples and never block a writer.
// - A written sample is in its readers' histories when the write returns: nothing is left to
//   acknowledge.
//
// Cost: a write copies the payload once (shared by all readers) and locks each reader's
// history in turn; a take locks one history. Both are thread-safe.

#include <dds/dds.h>

#include <chrono>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "common/mutex.h"
#include "proto/wire/topics.h"

namespace unthrottle::wire {

// One envelope as the bus carries it, shared by every reader it reaches.
struct InProcessMessage {
  uint64_t writer = 0;  // the writer's id, unique in the process (as a DDS publication handle)
  std::string sender;
  uint64_t sequence = 0;
  uint32_t type = 0;
  std::string payload;
  std::chrono::steady_clock::time_point written;  // when its write started
};
using InProcessSample = std::shared_ptr<const InProcessMessage>;

// One reader's history. Once given a guard condition (a DDS entity of the reader's
// participant), it keeps it triggered exactly while the history holds a sample, so that a DDS
// waitset wakes on it as on a DDS reader's read condition; without one it makes no DDS call.
// A writer wakes a reader blocked in Take after releasing the history's lock.
class InProcessHistory {
 public:
  InProcessHistory(const TopicSpec& topic, ReaderKind kind);

  // From now on sets and resets `guard` (triggered at once if a sample is there); the caller
  // owns it and keeps it while the history lives.
  void AttachGuard(dds_entity_t guard) UNTHROTTLE_EXCLUDES(mutex_);

  enum class Push { kDelivered, kClosed, kTimedOut };
  // Appends `sample`. When the history is full: a blocking push (a member kData reader of a
  // keep-all writer) waits for room until `deadline` (kTimedOut; `blocked` says whether it
  // waited at all), else the oldest sample gives way.
  Push Add(InProcessSample sample, bool may_block, std::chrono::steady_clock::time_point deadline,
           bool& blocked) UNTHROTTLE_EXCLUDES(mutex_);
  // The oldest sample, waiting until `deadline`; null if none came in time.
  InProcessSample Take(std::chrono::steady_clock::time_point deadline) UNTHROTTLE_EXCLUDES(mutex_);
  // The reader is going: writers blocked on it go on, later pushes are dropped.
  void Close() UNTHROTTLE_EXCLUDES(mutex_);

 private:
  void SetTriggered(bool triggered) UNTHROTTLE_REQUIRES(mutex_);

  const size_t capacity_;
  const bool blocks_;  // a full history holds back keep-all writers (a member kData reader)
  Mutex mutex_;
  CondVar has_sample_;  // a reader waits in Take
  CondVar has_room_;    // a writer waits in Add
  std::deque<InProcessSample> samples_ UNTHROTTLE_GUARDED_BY(mutex_);
  bool closed_ UNTHROTTLE_GUARDED_BY(mutex_) = false;
  dds_entity_t guard_ UNTHROTTLE_GUARDED_BY(mutex_) = 0;  // 0: none yet
  // Threads waiting in Take and in Add: signalled only when there is one.
  int waiting_readers_ UNTHROTTLE_GUARDED_BY(mutex_) = 0;
  int waiting_writers_ UNTHROTTLE_GUARDED_BY(mutex_) = 0;
};

// One topic of one run's bus: who writes and who reads it.
class InProcessTopic {
 public:
  // A new writer's id. RemoveWriter when it goes (its kept sample goes with it).
  uint64_t AddWriter() UNTHROTTLE_EXCLUDES(mutex_);
  void RemoveWriter(uint64_t writer) UNTHROTTLE_EXCLUDES(mutex_);
  // Matches `history`; a `late_joiner` (a kLatestState member) gets each live writer's
  // newest sample at once.
  void AddReader(std::shared_ptr<InProcessHistory> history, bool late_joiner)
      UNTHROTTLE_EXCLUDES(mutex_);
  void RemoveReader(const InProcessHistory* history) UNTHROTTLE_EXCLUDES(mutex_);

  using Readers = std::vector<std::shared_ptr<InProcessHistory>>;
  // The readers `sample` goes to (those matched now); with `keep`, it also becomes its
  // writer's kept sample for readers that join later. Atomic with AddReader: a joining
  // reader gets the sample either from here or as the kept one, never twice.
  std::shared_ptr<const Readers> Route(const InProcessSample& sample, bool keep)
      UNTHROTTLE_EXCLUDES(mutex_);

  int readers() const UNTHROTTLE_EXCLUDES(mutex_);
  int writers() const UNTHROTTLE_EXCLUDES(mutex_);

 private:
  mutable Mutex mutex_;
  // Replaced, never changed in place, so that a write routes over a snapshot without a copy.
  std::shared_ptr<const Readers> readers_ UNTHROTTLE_GUARDED_BY(mutex_) =
      std::make_shared<const Readers>();
  std::map<uint64_t, InProcessSample> kept_ UNTHROTTLE_GUARDED_BY(mutex_);  // by writer
  int writers_ UNTHROTTLE_GUARDED_BY(mutex_) = 0;
};

// The in-process topics of one run in this process. Shared by the run's participants that
// use it, and gone with the last of them.
class InProcessBus {
 public:
  // The bus of `run_id`, made on first use.
  static std::shared_ptr<InProcessBus> Of(const std::string& run_id);

  // The topic named `name`, made on first use; lives as long as the bus.
  InProcessTopic& Topic(const std::string& name) UNTHROTTLE_EXCLUDES(mutex_);

 private:
  Mutex mutex_;
  std::map<std::string, std::unique_ptr<InProcessTopic>> topics_ UNTHROTTLE_GUARDED_BY(mutex_);
};

}  // namespace unthrottle::wire
