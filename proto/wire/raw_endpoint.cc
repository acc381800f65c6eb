#include "proto/wire/raw_endpoint.h"

#include <limits>

#include "proto/wire/endpoint_transport.h"
#include "proto/wire/error.h"

namespace unthrottle::wire {

RawWriter::RawWriter(Participant& participant, const TopicSpec& topic)
    : topic_spec_(topic), hop_times_(HopCountersOf(topic.name)) {
  InProcessTopic* bus = participant.InProcess(topic);
  transport_ =
      bus != nullptr ? NewBusWriter(participant, topic, *bus) : NewDdsWriter(participant, topic);
}

RawWriter::~RawWriter() = default;

void RawWriter::Write(uint32_t type, std::string_view payload, std::chrono::nanoseconds encode) {
  WriteEnvelope(type, payload, encode);
  Flush();
}

void RawWriter::WriteBatched(uint32_t type, std::string_view payload,
                             std::chrono::nanoseconds encode) {
  WriteEnvelope(type, payload, encode);
}

void RawWriter::Flush() { transport_->Flush(); }

void RawWriter::WriteEnvelope(uint32_t type, std::string_view payload,
                              std::chrono::nanoseconds encode) {
  if (payload.size() > std::numeric_limits<uint32_t>::max())
    throw WireError(std::string("topic ") + topic_spec_.name + ": payload of " +
                    std::to_string(payload.size()) + " bytes is over 4 GiB");
  const auto started = std::chrono::steady_clock::now();
  const bool sent = transport_->Send(OutgoingEnvelope{++sequence_, type, payload, started});
  hop_times_.AddWrite(encode, std::chrono::steady_clock::now() - started);
  if (!sent) ThrowTimedOut();
}

void RawWriter::ThrowTimedOut() const {
  throw WireError(std::string("topic ") + topic_spec_.name + ": publish #" +
                  std::to_string(sequence_) + " could not complete within " +
                  std::to_string(topic_spec_.max_blocking.count()) +
                  " ms: readers full or not acknowledging (matched readers: " +
                  std::to_string(MatchedReaders()) + ")");
}

WriterStatistics RawWriter::Statistics() const { return transport_->Statistics(); }

int RawWriter::MatchedReaders() const { return transport_->MatchedReaders(); }

bool RawWriter::WaitForAcknowledgments(std::chrono::nanoseconds timeout) {
  return transport_->WaitForAcknowledgments(timeout);
}

RawReader::RawReader(Participant& participant, const TopicSpec& topic, uint32_t expected_type,
                     ReaderKind kind)
    : run_id_(participant.run_id()),
      topic_spec_(topic),
      expected_type_(expected_type),
      hop_times_(kind == ReaderKind::kMember ? &HopCountersOf(topic.name) : nullptr) {
  InProcessTopic* bus = participant.InProcess(topic);
  transport_ = bus != nullptr ? NewBusReader(participant, topic, kind, *bus)
                              : NewDdsReader(participant, topic, kind);
}

RawReader::~RawReader() = default;

bool RawReader::Take(std::chrono::nanoseconds timeout,
                     const std::function<bool(const EnvelopeView&)>& parse) {
  return transport_->Take(
      std::chrono::steady_clock::now() + timeout,
      [this, &parse](const Arrival& arrival) { return Accept(arrival, parse); });
}

bool RawReader::Accept(const Arrival& arrival,
                       const std::function<bool(const EnvelopeView&)>& parse) {
  if (!arrival.decoded) {
    ++stats_.truncated;
    return false;
  }
  if (arrival.run_id != run_id_) {
    ++stats_.foreign;
    return false;
  }
  const EnvelopeView& view = arrival.envelope;
  if (view.sender.empty() || view.sequence == 0) {
    ++stats_.truncated;
    return false;
  }
  // Sequence numbers first: a damaged envelope still tells its writer's progress.
  if (!CheckSequence(arrival.writer, view.sender, view.sequence)) return false;
  if (view.payload_size != arrival.declared_payload_size) {
    ++stats_.truncated;
    return false;
  }
  if (view.type != expected_type_) {
    ++stats_.wrong_type;
    return false;
  }
  const auto parse_started = std::chrono::steady_clock::now();
  if (!parse(view)) {
    ++stats_.malformed;
    return false;
  }
  if (hop_times_ != nullptr)
    hop_times_->AddTake(arrival.transit, std::chrono::steady_clock::now() - parse_started);
  ++stats_.received;
  return true;
}

bool RawReader::CheckSequence(uint64_t writer, std::string_view sender, uint64_t sequence) {
  auto [found, inserted] = writer_index_.emplace(writer, writers_.size());
  if (inserted) writers_.push_back(WriterRecord{std::string(sender), 0, 0});
  WriterRecord& record = writers_[found->second];
  // A reader that joins late starts wherever the writer is: only holes after the first
  // sample seen from a writer are losses.
  if (record.last_sequence != 0) {
    if (sequence <= record.last_sequence) {
      ++stats_.duplicates;
      return false;
    }
    const uint64_t skipped = sequence - record.last_sequence - 1;
    record.gaps += skipped;
    (topic_spec_.kind == TopicKind::kLatestState ? stats_.superseded : stats_.gaps) += skipped;
  }
  record.last_sequence = sequence;
  return true;
}

dds_entity_t RawReader::reader() const { return transport_->dds_reader(); }

dds_entity_t RawReader::condition() const { return transport_->condition(); }

int RawReader::MatchedWriters() const { return transport_->MatchedWriters(); }

}  // namespace unthrottle::wire
