#pragma once
// The untyped writer and reader of envelopes. Publisher<Msg> and Subscriber<Msg> are thin
// typed layers over these; everything DDS-specific (QoS, partitions, sequence numbers, gap
// counting, rejection of bad envelopes) happens here.

#include <dds/dds.h>

#include <chrono>
#include <cstdint>
#include <map>
#include <optional>
#include <string>

#include "proto/wire/participant.h"
#include "proto/wire/topics.h"

namespace unthrottle::wire {

class RawWriter {
 public:
  RawWriter(Participant& participant, const TopicSpec& topic);
  ~RawWriter();
  RawWriter(const RawWriter&) = delete;
  RawWriter& operator=(const RawWriter&) = delete;

  // Writes one envelope with the next sequence number (1, 2, ...). Blocks while the
  // readers' resource limits are full, at most the topic's blocking time; throws WireError
  // if that passes.
  void Write(uint32_t type, const std::string& payload);
  uint64_t written() const { return sequence_; }
  // Number of readers currently matched (for start-up synchronisation in tests/launcher).
  int MatchedReaders() const;

 private:
  Participant& participant_;
  dds_entity_t topic_ = 0;
  dds_entity_t publisher_ = 0;
  dds_entity_t writer_ = 0;
  uint64_t sequence_ = 0;
};

struct ReceiveStats {
  uint64_t received = 0;    // valid envelopes delivered to the caller
  uint64_t gaps = 0;        // sequence numbers skipped, summed over writers
  uint64_t malformed = 0;   // payload that does not parse, or a truncated envelope
  uint64_t wrong_type = 0;  // envelope of another message type
  uint64_t foreign = 0;     // envelope stamped with another run id
};

struct RawEnvelope {
  std::string sender;
  uint64_t sequence = 0;
  uint32_t type = 0;
  std::string payload;
};

class RawReader {
 public:
  RawReader(Participant& participant, const TopicSpec& topic, uint32_t expected_type);
  ~RawReader();
  RawReader(const RawReader&) = delete;
  RawReader& operator=(const RawReader&) = delete;

  // The next envelope of the expected type, waiting at most `timeout`; nullopt on timeout.
  // Envelopes of the wrong type or with another run id are counted and skipped.
  std::optional<RawEnvelope> Take(std::chrono::nanoseconds timeout);
  // Counts a payload the typed layer could not parse.
  void CountMalformed() { ++stats_.malformed; }
  const ReceiveStats& stats() const { return stats_; }
  dds_entity_t reader() const { return reader_; }
  // Number of writers currently matched.
  int MatchedWriters() const;

 private:
  Participant& participant_;
  uint32_t expected_type_;
  dds_entity_t topic_ = 0;
  dds_entity_t subscriber_ = 0;
  dds_entity_t reader_ = 0;
  dds_entity_t waitset_ = 0;
  dds_entity_t read_condition_ = 0;
  std::map<std::string, uint64_t> last_sequence_;
  ReceiveStats stats_;
};

}  // namespace unthrottle::wire
