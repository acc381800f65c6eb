#pragma once
// The untyped writer and reader of envelopes. Publisher<Msg> and Subscriber<Msg> are thin
// typed layers over these. Each endpoint carries its envelopes on one transport, chosen when
// it is made (endpoint_transport.h): DDS, or the run's in-process bus for a topic its
// participant carries in-process (ParticipantOptions::in_process_topics; in_process_bus.h says
// how the bus keeps the topic's QoS). Whichever it is, the endpoint numbers what it writes,
// counts gaps and rejects bad envelopes (and counts them), and records hop times, the same way.
//
// Neither class is thread-safe: one thread uses an endpoint (several endpoints of one
// Participant may be used from different threads).

#include <dds/dds.h>

#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "proto/wire/hop_times.h"
#include "proto/wire/participant.h"
#include "proto/wire/topics.h"

namespace unthrottle::wire {

class WriterTransport;
class ReaderTransport;
struct Arrival;

// Cyclone's own counters of one writer, since it was created.
// In-process: nothing is resent; throttled writes are those that waited for a full reader.
struct WriterStatistics {
  uint64_t retransmitted_bytes = 0;  // resent after readers reported them missing
  uint32_t throttle_count = 0;       // writes that blocked on unacknowledged data
  uint64_t throttled_ns = 0;         // time spent blocked in them
};

class RawWriter {
 public:
  // Throws WireError naming the topic if DDS refuses the topic or writer.
  RawWriter(Participant& participant, const TopicSpec& topic);
  ~RawWriter();
  RawWriter(const RawWriter&) = delete;
  RawWriter& operator=(const RawWriter&) = delete;

  // Writes one envelope with the next sequence number (1, 2, ...) and sends it at once
  // (with whatever WriteBatched left waiting). Blocks while the writer's unacknowledged data
  // is above its watermark (readers full or slow), at most the topic's blocking time; then
  // throws WireError naming the topic. A failed write still uses up its sequence number, so
  // readers that did not get it count a gap.
  // `encode`: how long the caller took to serialise `payload`, for this topic's HopTimes.
  void Write(uint32_t type, std::string_view payload,
             std::chrono::nanoseconds encode = std::chrono::nanoseconds(0));
  // As Write, but a small envelope may wait in the writer, packed with the next ones into
  // one datagram, until Flush(), the next Write() or a full datagram: throughput for bursts
  // of small messages at the price of latency. Local readers get it at once either way.
  void WriteBatched(uint32_t type, std::string_view payload,
                    std::chrono::nanoseconds encode = std::chrono::nanoseconds(0));
  // Sends what WriteBatched left waiting (in-process: nothing ever waits).
  void Flush();
  uint64_t written() const { return sequence_; }
  // Readers currently matched (for start-up synchronisation, see WaitForMatched).
  int MatchedReaders() const;
  // Blocks until every matched reader acknowledged everything written, at most `timeout`;
  // false on timeout. Flushes first. For a clean exit after the last write. In-process a
  // write is in its readers' histories when it returns: true at once.
  bool WaitForAcknowledgments(std::chrono::nanoseconds timeout);
  WriterStatistics Statistics() const;
  const TopicSpec& topic() const { return topic_spec_; }

 private:
  void WriteEnvelope(uint32_t type, std::string_view payload, std::chrono::nanoseconds encode);
  [[noreturn]] void ThrowTimedOut() const;

  TopicSpec topic_spec_;
  uint64_t sequence_ = 0;
  HopCounters& hop_times_;
  std::unique_ptr<WriterTransport> transport_;
};

struct ReceiveStats {
  uint64_t received = 0;    // valid envelopes delivered to the caller
  uint64_t gaps = 0;        // kData: sequence numbers never seen, summed over writers
  uint64_t superseded = 0;  // kLatestState: older samples replaced before they were taken
  uint64_t duplicates = 0;  // a sequence number at or below one already seen from its writer
  uint64_t malformed = 0;   // payload that does not parse as the expected message
  uint64_t truncated = 0;   // envelope cut short, without sender or sequence number, or
                            // whose payload is not as long as its payload_size says
  uint64_t wrong_type = 0;  // envelope of another message type
  uint64_t foreign = 0;     // envelope stamped with another run id
  uint64_t rejected() const { return duplicates + malformed + truncated + wrong_type + foreign; }
};

// One writer as its readers know it: a restarted sender is a new writer, numbering from 1.
struct WriterRecord {
  std::string sender;
  uint64_t last_sequence = 0;
  uint64_t gaps = 0;  // or superseded samples, for kLatestState
};

// An envelope; the payload points into its transport's buffer and is valid only during the
// callback that receives it.
struct EnvelopeView {
  std::string_view sender;
  uint64_t sequence = 0;
  uint32_t type = 0;
  const uint8_t* payload = nullptr;
  size_t payload_size = 0;
};

class RawReader {
 public:
  // Throws WireError naming the topic if DDS refuses the topic or reader. `kind`: see
  // ReaderKind (topics.h); an observer never slows the topic's writers.
  RawReader(Participant& participant, const TopicSpec& topic, uint32_t expected_type,
            ReaderKind kind = ReaderKind::kMember);
  ~RawReader();
  RawReader(const RawReader&) = delete;
  RawReader& operator=(const RawReader&) = delete;

  // Takes envelopes until one of the expected type is accepted by `parse` (false: its
  // payload does not parse, counted as malformed), waiting at most `timeout` in total;
  // false on timeout. Envelopes of another run or type, truncated ones and duplicates are
  // counted and skipped; every writer's sequence numbers are checked for gaps first.
  bool Take(std::chrono::nanoseconds timeout,
            const std::function<bool(const EnvelopeView&)>& parse);
  const ReceiveStats& stats() const { return stats_; }
  // Every writer seen so far, in the order first seen.
  std::vector<WriterRecord> Writers() const { return writers_; }
  // The DDS reader; 0 for an in-process one.
  dds_entity_t reader() const;
  // A condition of the participant, triggered exactly while the reader holds samples (valid
  // or not), on either transport: a DDS read condition or, in-process, a guard condition.
  // The reader owns it; WaitSet attaches it. In-process it is made on first use (throws
  // WireError if DDS refuses it): until then the reader makes no DDS call per sample.
  dds_entity_t condition() const;
  // Writers currently matched.
  int MatchedWriters() const;
  const TopicSpec& topic() const { return topic_spec_; }

 private:
  // Every check of one arrived sample, in order: an envelope of this run, whole, not a
  // duplicate (gaps counted first), of the expected type, parsed by `parse`. Counts what it
  // rejects; counts the sample and its hop times if accepted.
  bool Accept(const Arrival& arrival, const std::function<bool(const EnvelopeView&)>& parse);
  // Sequence bookkeeping for one envelope; false if it is a duplicate.
  bool CheckSequence(uint64_t writer, std::string_view sender, uint64_t sequence);

  const std::string run_id_;
  TopicSpec topic_spec_;
  uint32_t expected_type_;
  std::map<uint64_t, size_t> writer_index_;  // by the transport's writer id
  std::vector<WriterRecord> writers_;
  ReceiveStats stats_;
  HopCounters* hop_times_;  // null for an observer, which is not on any role's path
  std::unique_ptr<ReaderTransport> transport_;
};

}  // namespace unthrottle::wire
