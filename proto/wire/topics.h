#pragma once
// The run's topics and the QoS family each one uses (ARCHITECTURE.md "Topics and messages").

namespace unthrottle::wire {

enum class TopicKind {
  // reliable, transient-local, keep-last 1: a late or restarted reader gets the latest at once.
  kLatestState,
  // reliable, volatile, keep-all with resource limits and a bounded blocking time; flow
  // control above it (credits) keeps writers from outrunning readers.
  kData,
};

struct TopicSpec {
  const char* name;
  TopicKind kind;
};

inline constexpr TopicSpec kWeightsTopic{"weights", TopicKind::kLatestState};
inline constexpr TopicSpec kCreditTopic{"credit", TopicKind::kData};
inline constexpr TopicSpec kTransitionsTopic{"transitions", TopicKind::kData};
inline constexpr TopicSpec kEpisodesTopic{"episodes", TopicKind::kData};
inline constexpr TopicSpec kSampleRequestsTopic{"sample_requests", TopicKind::kData};
inline constexpr TopicSpec kSampleBatchesTopic{"sample_batches", TopicKind::kData};
inline constexpr TopicSpec kEvalSnapshotsTopic{"eval_snapshots", TopicKind::kData};
inline constexpr TopicSpec kEvalResultsTopic{"eval_results", TopicKind::kData};
inline constexpr TopicSpec kStatsTopic{"stats", TopicKind::kData};
inline constexpr TopicSpec kControlTopic{"control", TopicKind::kData};

}  // namespace unthrottle::wire
