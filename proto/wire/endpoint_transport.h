#pragma once
// What carries a RawWriter's and a RawReader's envelopes: DDS (dds_endpoint.cc) or the run's
// in-process bus (bus_endpoint.cc), chosen once when the endpoint is made. The endpoints keep
// everything the two share (sequence numbers, hop times, gap and rejection counts); a
// transport only moves envelopes and answers for its own matching, acknowledgement and
// statistics. Internal to the wire: roles use Publisher and Subscriber (pubsub.h).
//
// Like the endpoints, a transport is used by one thread.

#include <dds/dds.h>

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string_view>

#include "proto/wire/in_process_bus.h"
#include "proto/wire/participant.h"
#include "proto/wire/raw_endpoint.h"
#include "proto/wire/topics.h"

namespace unthrottle::wire {

// One envelope to send, numbered by its RawWriter.
struct OutgoingEnvelope {
  uint64_t sequence = 0;
  uint32_t type = 0;
  std::string_view payload;
  std::chrono::steady_clock::time_point started;  // when the write began
};

class WriterTransport {
 public:
  virtual ~WriterTransport() = default;
  // Sends `envelope`, or queues it for the next Flush (DDS write batching; local readers get
  // it at once either way); false if the topic's blocking time passed with readers full or
  // not acknowledging. Throws WireError naming the topic for any other failure.
  virtual bool Send(const OutgoingEnvelope& envelope) = 0;
  // Sends what Send queued (the bus queues nothing).
  virtual void Flush() = 0;
  virtual int MatchedReaders() const = 0;
  // See RawWriter::WaitForAcknowledgments.
  virtual bool WaitForAcknowledgments(std::chrono::nanoseconds timeout) = 0;
  virtual WriterStatistics Statistics() const = 0;
};

// One sample as a reader's transport found it, before RawReader's checks.
struct Arrival {
  bool decoded = true;  // false: the bytes are not an envelope at all
  std::string_view run_id;
  uint64_t writer = 0;    // the writing endpoint, unique among those this reader can meet
  EnvelopeView envelope;  // payload_size: the payload bytes present
  uint64_t declared_payload_size = 0;   // what the envelope says it carries
  std::chrono::nanoseconds transit{0};  // from the write's start to the take
};

class ReaderTransport {
 public:
  virtual ~ReaderTransport() = default;
  // Hands `accept` each sample in arrival order until it returns true (then true) or
  // `deadline` passes first (false). The arrival's bytes are valid during the call only.
  virtual bool Take(std::chrono::steady_clock::time_point deadline,
                    const std::function<bool(const Arrival&)>& accept) = 0;
  virtual int MatchedWriters() const = 0;
  // A condition of the reader's participant, triggered exactly while the reader holds
  // samples; owned by the transport (a WaitSet attaches it). May be made on first use.
  virtual dds_entity_t condition() const = 0;
  // The DDS reader, 0 for an in-process one.
  virtual dds_entity_t dds_reader() const = 0;
};

// Throw WireError naming the topic if DDS refuses what they create.
std::unique_ptr<WriterTransport> NewDdsWriter(Participant& participant, const TopicSpec& topic);
std::unique_ptr<ReaderTransport> NewDdsReader(Participant& participant, const TopicSpec& topic,
                                              ReaderKind kind);
// On `bus`, the topic's in-process carrier (Participant::InProcess).
std::unique_ptr<WriterTransport> NewBusWriter(Participant& participant, const TopicSpec& topic,
                                              InProcessTopic& bus);
std::unique_ptr<ReaderTransport> NewBusReader(Participant& participant, const TopicSpec& topic,
                                              ReaderKind kind, InProcessTopic& bus);

}  // namespace unthrottle::wire
