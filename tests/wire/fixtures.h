#pragma once
// Messages and helpers shared by the wire tests and their peer process (wire_peer.cc).

#include <chrono>
#include <cstdint>
#include <string>
#include <string_view>

#include "proto/wire/participant.h"
#include "proto/wire/topics.h"
#include "unthrottle/messages.pb.h"

namespace unthrottle::wire::testing {

// The two directions of wire_peer's echo.
inline constexpr TopicSpec kEchoRequestTopic{"echo_request", TopicKind::kData};
inline constexpr TopicSpec kEchoReplyTopic{"echo_reply", TopicKind::kData};
// wire_peer's reader that never takes: a writer fills it and then times out.
inline constexpr TopicSpec kStallTopic{"stall", TopicKind::kData, /*max_samples=*/4,
                                       /*max_blocking=*/std::chrono::milliseconds(200)};

// wire_peer's reader that takes nothing but has room for everything sent: it acknowledges
// while its process runs. The same topic kept-all and kept-last by the writer.
inline constexpr TopicSpec kSilentKeepAllTopic{"silent_keep_all", TopicKind::kData,
                                               /*max_samples=*/100000,
                                               /*max_blocking=*/std::chrono::milliseconds(500)};
inline constexpr TopicSpec kSilentKeepLastTopic{"silent_keep_last", TopicKind::kData,
                                                /*max_samples=*/100000,
                                                /*max_blocking=*/std::chrono::milliseconds(500),
                                                /*writer_depth=*/1};

// A run id no other test (or test process) on the machine uses: tag and pid and a counter.
std::string UniqueRunId(const std::string& tag);

// Options for `run_id` with `profile`; profiles without peers of their own (multihost,
// secure) get this machine's loopback address as their one peer.
ParticipantOptions Options(const std::string& run_id, const std::string& sender,
                           const std::string& profile = "loopback");

// The toy's batch of `count` transitions (obs 2, act 1) whose values derive from `index`.
msg::TransitionBatch ToyBatch(uint64_t index, uint32_t count);

// A SampleBatch of about `bytes` serialised bytes (obs 259, act 2, values from `index`).
msg::SampleBatch LargeSampleBatch(uint64_t index, size_t bytes);

// PolicyWeights of about `bytes` serialised bytes with the given version.
msg::PolicyWeights Weights(uint64_t version, size_t bytes);

// 64-bit FNV-1a, continuing from `hash`.
uint64_t Fnv1a(std::string_view bytes, uint64_t hash = 14695981039346656037ull);

}  // namespace unthrottle::wire::testing
