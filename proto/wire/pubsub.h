#pragma once
// Typed publish/subscribe over the envelope: Publisher<Msg> serialises, Subscriber<Msg>
// parses and rejects (and counts) what does not parse.

#include <chrono>
#include <optional>
#include <string>
#include <utility>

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
  // See RawWriter::Write for blocking and errors.
  void Publish(const Msg& message) {
    message.SerializeToString(&buffer_);
    writer_.Write(MessageTypeIdOf<Msg>(), buffer_);
  }
  uint64_t published() const { return writer_.written(); }
  int MatchedReaders() const { return writer_.MatchedReaders(); }

 private:
  RawWriter writer_;
  std::string buffer_;
};

template <class Msg>
class Subscriber {
 public:
  Subscriber(Participant& participant, const TopicSpec& topic)
      : reader_(participant, topic, MessageTypeIdOf<Msg>()) {}

  // The next valid message, waiting at most `timeout` in total; nullopt on timeout.
  std::optional<Received<Msg>> Take(std::chrono::nanoseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      auto remaining = deadline - std::chrono::steady_clock::now();
      if (remaining < std::chrono::nanoseconds(0)) remaining = std::chrono::nanoseconds(0);
      std::optional<RawEnvelope> raw = reader_.Take(remaining);
      if (!raw) return std::nullopt;
      Received<Msg> received;
      if (!received.message.ParseFromString(raw->payload)) {
        reader_.CountMalformed();
        continue;
      }
      received.sender = std::move(raw->sender);
      received.sequence = raw->sequence;
      return received;
    }
  }
  // Non-blocking: the next message already there, if any.
  std::optional<Received<Msg>> Poll() { return Take(std::chrono::nanoseconds(0)); }

  const ReceiveStats& stats() const { return reader_.stats(); }
  dds_entity_t reader() const { return reader_.reader(); }
  int MatchedWriters() const { return reader_.MatchedWriters(); }

 private:
  RawReader reader_;
};

}  // namespace unthrottle::wire
