#pragma once
// Typed publish/subscribe over the envelope: Publisher<Msg> serialises, Subscriber<Msg>
// parses and rejects (and counts) what does not parse. Like the raw endpoints, each is used
// by one thread.

#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "proto/wire/message_type.h"
#include "proto/wire/raw_endpoint.h"

namespace unthrottle::wire {

template <class Msg>
struct Received {
  Msg message;
  std::string sender;
  uint64_t sequence = 0;
};

template <class Msg>
class Publisher {
 public:
  Publisher(Participant& participant, const TopicSpec& topic) : writer_(participant, topic) {}
  // Sends at once. See RawWriter::Write for blocking and errors.
  void Publish(const Msg& message) {
    const Serialised serialised = TimedSerialise(message);
    writer_.Write(MessageTypeIdOf<Msg>(), serialised.bytes, serialised.took);
  }
  // May wait to share a datagram with the next ones until Flush() or the next Publish(); see
  // RawWriter::WriteBatched. For bursts of small messages (credits to every actor).
  void PublishBatched(const Msg& message) {
    const Serialised serialised = TimedSerialise(message);
    writer_.WriteBatched(MessageTypeIdOf<Msg>(), serialised.bytes, serialised.took);
  }
  void Flush() { writer_.Flush(); }
  uint64_t published() const { return writer_.written(); }
  int MatchedReaders() const { return writer_.MatchedReaders(); }
  // See RawWriter::WaitForAcknowledgments.
  bool WaitForAcknowledgments(std::chrono::nanoseconds timeout) {
    return writer_.WaitForAcknowledgments(timeout);
  }
  WriterStatistics Statistics() const { return writer_.Statistics(); }
  const TopicSpec& topic() const { return writer_.topic(); }

 private:
  struct Serialised {
    std::string_view bytes;
    std::chrono::nanoseconds took;  // for the topic's HopTimes
  };
  // Into a buffer kept between publishes (no allocation, and unlike std::string::resize no
  // zero-filling of what is overwritten anyway); valid until the next call.
  Serialised TimedSerialise(const Msg& message) {
    const auto started = std::chrono::steady_clock::now();
    const size_t size = message.ByteSizeLong();
    if (size > capacity_) {
      capacity_ = size + size / 4;
      buffer_ = std::make_unique<uint8_t[]>(capacity_);
    }
    message.SerializeWithCachedSizesToArray(buffer_.get());
    return {std::string_view(reinterpret_cast<const char*>(buffer_.get()), size),
            std::chrono::steady_clock::now() - started};
  }

  RawWriter writer_;
  std::unique_ptr<uint8_t[]> buffer_;
  size_t capacity_ = 0;
};

template <class Msg>
class Subscriber {
 public:
  // `kind`: a role of the run (the topic's QoS) or an observer that never slows the writers.
  Subscriber(Participant& participant, const TopicSpec& topic,
             ReaderKind kind = ReaderKind::kMember)
      : reader_(participant, topic, MessageTypeIdOf<Msg>(), kind) {}

  // The next valid message, waiting at most `timeout` in total; nullopt on timeout.
  std::optional<Received<Msg>> Take(std::chrono::nanoseconds timeout) {
    std::optional<Received<Msg>> received(std::in_place);
    if (!TakeInto(*received, timeout)) return std::nullopt;
    return received;
  }
  // As Take, but into `received`, whose message keeps its buffers from one take to the
  // next: no allocation per message in a receive loop. `received` is unspecified when false.
  bool TakeInto(Received<Msg>& received, std::chrono::nanoseconds timeout) {
    return reader_.Take(timeout, [&received](const EnvelopeView& envelope) {
      if (!received.message.ParseFromArray(envelope.payload,
                                           static_cast<int>(envelope.payload_size)))
        return false;
      received.sender.assign(envelope.sender);
      received.sequence = envelope.sequence;
      return true;
    });
  }
  // Non-blocking: the next valid message already there, if any.
  std::optional<Received<Msg>> Poll() { return Take(std::chrono::nanoseconds(0)); }

  const ReceiveStats& stats() const { return reader_.stats(); }
  // Every writer seen so far with its last sequence number and gaps.
  std::vector<WriterRecord> Writers() const { return reader_.Writers(); }
  // The DDS reader; 0 for an in-process one.
  dds_entity_t reader() const { return reader_.reader(); }
  // What a WaitSet watches.
  const RawReader& raw() const { return reader_; }
  int MatchedWriters() const { return reader_.MatchedWriters(); }
  const TopicSpec& topic() const { return reader_.topic(); }

 private:
  RawReader reader_;
};

// Readers matched by a publisher, writers matched by a subscriber.
template <class Msg>
int Matched(const Publisher<Msg>& publisher) {
  return publisher.MatchedReaders();
}
template <class Msg>
int Matched(const Subscriber<Msg>& subscriber) {
  return subscriber.MatchedWriters();
}

// Waits until `endpoint` (a Publisher: its readers; a Subscriber: its writers) has at least
// `count` matches, at most `timeout`; false on timeout. A volatile reader misses what was
// written before it matched, so a writer waits for its expected readers before its first
// publish (the run protocol's discovery rule).
template <class Endpoint>
bool WaitForMatched(const Endpoint& endpoint, int count, std::chrono::nanoseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    if (Matched(endpoint) >= count) return true;
    if (std::chrono::steady_clock::now() >= deadline) return false;
    // Discovery takes milliseconds; polling keeps the endpoint's status untouched.
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
}

}  // namespace unthrottle::wire
