#pragma once
// The run's topics and the QoS family each one uses (docs/ARCHITECTURE.md "Topics and messages";
// proto/wire/qos.h turns a TopicSpec into DDS QoS).

#include <chrono>
#include <cstdint>

namespace unthrottle::wire {

enum class TopicKind {
  // Reliable, transient-local, keep-last 1 (with the matching durability service): a late or
  // restarted reader gets the latest sample at once. A reader that takes slowly sees only the
  // newest; the ones it never saw are counted as superseded, not as gaps.
  kLatestState,
  // Reliable, volatile, keep-all with resource limits and a bounded blocking time; flow
  // control above it (credits) keeps writers from outrunning readers.
  kData,
};

struct TopicSpec {
  const char* name;
  TopicKind kind;
  // kData: samples a reader holds before its writers block (samples, not bytes).
  int32_t max_samples = 1024;
  // The longest a publish waits for readers to make room (kData) or to acknowledge
  // (kLatestState, rarely) before it fails with WireError.
  std::chrono::milliseconds max_blocking = std::chrono::seconds(10);
  // kData: what the writer keeps for readers that have not acknowledged. 0: every sample
  // (keep-all), so a reader that stops acknowledging (its process killed, its host cut off)
  // holds the writer back at its watermark until DDS declares that reader's participant gone
  // (the lease, deploy/dds/README.md). N > 0: the newest N (keep-last): Cyclone never
  // throttles a keep-last writer (it gives it the maximum watermark), so no remote reader
  // ever holds it back, however large N x message size; a reader that falls N samples behind
  // loses the older ones (gaps). N bounds only the memory a silent reader costs (N messages
  // kept for it). For topics whose messages are sent again anyway: credit (republished),
  // evaluation snapshots (resent until answered). A full local reader (same process, or the
  // in-process bus) still holds a keep-last writer back, at most max_blocking.
  int32_t writer_depth = 0;
};

// Who a reader is. Writers count either kind among their matched readers (WaitForMatched), so
// an observer should not read a topic whose writer waits for a role's reader before its first
// publish: it could stand in for that role's missing reader.
enum class ReaderKind {
  // One of the run's roles: the topic's own QoS above. A reliable keep-all reader that falls
  // behind holds its writers back; that is the flow control the run relies on.
  kMember,
  // Watches without ever slowing a writer (the monitor): best-effort, volatile, keep-last
  // kObserverDepth whatever the topic's kind. What it does not take in time is dropped and
  // counted (gaps for kData, superseded for kLatestState); it gets no earlier samples.
  kObserver,
};

// Samples an observer holds; older ones give way to newer.
inline constexpr int32_t kObserverDepth = 256;

inline constexpr TopicSpec kWeightsTopic{"weights", TopicKind::kLatestState};
// The replay republishes every actor's credit every 200 ms: a lost one costs nothing, and a
// dead actor's reader must not hold back the living actors' credit.
inline constexpr TopicSpec kCreditTopic{"credit", TopicKind::kData, /*max_samples=*/1024,
                                        /*max_blocking=*/std::chrono::seconds(10),
                                        /*writer_depth=*/256};
inline constexpr TopicSpec kTransitionsTopic{"transitions", TopicKind::kData};
inline constexpr TopicSpec kEpisodesTopic{"episodes", TopicKind::kData};
inline constexpr TopicSpec kSampleRequestsTopic{"sample_requests", TopicKind::kData};
inline constexpr TopicSpec kSampleBatchesTopic{"sample_batches", TopicKind::kData};
// The learner resends a snapshot until its result comes back: one kept, so a dead evaluator
// never blocks the learner and costs at most one snapshot of memory (a driving policy's is
// about 300 kB).
inline constexpr TopicSpec kEvalSnapshotsTopic{"eval_snapshots", TopicKind::kData,
                                               /*max_samples=*/1024,
                                               /*max_blocking=*/std::chrono::seconds(10),
                                               /*writer_depth=*/1};
inline constexpr TopicSpec kEvalResultsTopic{"eval_results", TopicKind::kData};
inline constexpr TopicSpec kStatsTopic{"stats", TopicKind::kData};
inline constexpr TopicSpec kControlTopic{"control", TopicKind::kData};

// The topics that stay between a run's roles: no observer outside the run (the monitor, the
// launcher) reads them, so embedded mode may carry them on the in-process bus
// (ParticipantOptions::in_process_topics). stats, episodes, eval_results and control stay on
// DDS, where the monitor watches them.
inline constexpr TopicSpec kInProcessTopics[] = {kWeightsTopic,       kCreditTopic,
                                                 kTransitionsTopic,   kSampleRequestsTopic,
                                                 kSampleBatchesTopic, kEvalSnapshotsTopic};

}  // namespace unthrottle::wire
