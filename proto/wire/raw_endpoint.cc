#include "proto/wire/raw_endpoint.h"

#include <dds/ddsi/ddsi_serdata.h>

#include <limits>

#include "envelope.h"
#include "proto/wire/envelope_cdr.h"
#include "proto/wire/error.h"
#include "proto/wire/qos.h"

namespace unthrottle::wire {
namespace {

// The serialised bytes of a taken sample, released with it.
class SerdataRef {
 public:
  explicit SerdataRef(ddsi_serdata* serdata) : serdata_(serdata) {
    const uint32_t size = ddsi_serdata_size(serdata);
    ref_serdata_ = ddsi_serdata_to_ser_ref(serdata, 0, size, &ref_);
  }
  ~SerdataRef() {
    ddsi_serdata_to_ser_unref(ref_serdata_, &ref_);
    ddsi_serdata_unref(serdata_);
  }
  SerdataRef(const SerdataRef&) = delete;
  SerdataRef& operator=(const SerdataRef&) = delete;
  const uint8_t* data() const { return static_cast<const uint8_t*>(ref_.iov_base); }
  size_t size() const { return ref_.iov_len; }

 private:
  ddsi_serdata* serdata_;
  ddsi_serdata* ref_serdata_;
  ddsrt_iovec_t ref_;
};

std::string Failure(const TopicSpec& topic, const std::string& what, dds_return_t code) {
  return std::string("topic ") + topic.name + ": " + what + ": " + dds_strretcode(code);
}

dds_entity_t CreateTopic(const Participant& participant, const TopicSpec& topic) {
  const dds_entity_t handle =
      dds_create_topic(participant.handle(), &unthrottle_wire_Envelope_desc, topic.name,
                       /*qos=*/nullptr, /*listener=*/nullptr);
  if (handle < 0) throw WireError(Failure(topic, "cannot create the DDS topic", handle));
  return handle;
}

}  // namespace

RawWriter::RawWriter(Participant& participant, const TopicSpec& topic)
    : participant_(participant),
      topic_spec_(topic),
      hop_times_(HopCountersOf(topic.name)),
      in_process_(participant.InProcess(topic)) {
  if (in_process_ != nullptr) {
    in_process_id_ = in_process_->AddWriter();
    return;
  }
  try {
    topic_ = CreateTopic(participant, topic);
    publisher_ = dds_create_publisher(participant.handle(),
                                      PartitionQos(participant.run_id()).get(), nullptr);
    if (publisher_ < 0) throw WireError(Failure(topic, "cannot create a publisher", publisher_));
    writer_ = dds_create_writer(publisher_, topic_, WriterQos(topic).get(), nullptr);
    if (writer_ < 0) throw WireError(Failure(topic, "cannot create a writer", writer_));
    statistics_ = dds_create_statistics(writer_);
    if (statistics_ == nullptr)
      throw WireError(std::string("topic ") + topic.name + ": no writer statistics");
  } catch (...) {
    Release();
    throw;
  }
}

RawWriter::~RawWriter() { Release(); }

void RawWriter::Release() {
  if (in_process_ != nullptr) {
    in_process_->RemoveWriter(in_process_id_);
    return;
  }
  if (statistics_ != nullptr) dds_delete_statistics(statistics_);
  // What WriteBatched left waiting goes out; Cyclone lingers to deliver what is unacknowledged.
  if (writer_ > 0) Flush();
  if (publisher_ > 0) dds_delete(publisher_);  // and its writer
  if (topic_ > 0) dds_delete(topic_);
}

void RawWriter::Write(uint32_t type, std::string_view payload, std::chrono::nanoseconds encode) {
  WriteEnvelope(type, payload, encode);
  Flush();
}

void RawWriter::WriteBatched(uint32_t type, std::string_view payload,
                             std::chrono::nanoseconds encode) {
  WriteEnvelope(type, payload, encode);
}

// The domain batches writes (DomainConfig sets Internal/WriteBatch), so dds_write only queues
// the datagram; dds_write_flush sends it.
void RawWriter::Flush() {
  if (in_process_ == nullptr) dds_write_flush(writer_);
}

void RawWriter::WriteEnvelope(uint32_t type, std::string_view payload,
                              std::chrono::nanoseconds encode) {
  if (payload.size() > std::numeric_limits<uint32_t>::max())
    throw WireError(std::string("topic ") + topic_spec_.name + ": payload of " +
                    std::to_string(payload.size()) + " bytes is over 4 GiB");
  if (in_process_ != nullptr) {
    const auto write_started = std::chrono::steady_clock::now();
    ++sequence_;
    WriteInProcess(type, payload, write_started);
    hop_times_.AddWrite(encode, std::chrono::steady_clock::now() - write_started);
    return;
  }
  unthrottle_wire_Envelope envelope{};
  // Cyclone only reads the sample; the casts drop const for its C struct.
  envelope.run_id = const_cast<char*>(participant_.run_id().c_str());
  envelope.sender = const_cast<char*>(participant_.sender().c_str());
  envelope.sequence_number = ++sequence_;
  envelope.type = type;
  envelope.payload_size = static_cast<uint32_t>(payload.size());
  envelope.payload._maximum = envelope.payload_size;
  envelope.payload._length = envelope.payload_size;
  envelope.payload._buffer = reinterpret_cast<uint8_t*>(const_cast<char*>(payload.data()));
  envelope.payload._release = false;
  const auto write_started = std::chrono::steady_clock::now();
  const dds_return_t result = dds_write(writer_, &envelope);
  hop_times_.AddWrite(encode, std::chrono::steady_clock::now() - write_started);
  if (result == DDS_RETCODE_TIMEOUT) ThrowTimedOut();
  if (result < 0) throw WireError(Failure(topic_spec_, "dds_write", result));
}

void RawWriter::ThrowTimedOut() const {
  throw WireError(std::string("topic ") + topic_spec_.name + ": publish #" +
                  std::to_string(sequence_) + " could not complete within " +
                  std::to_string(topic_spec_.max_blocking.count()) +
                  " ms: readers full or not acknowledging (matched readers: " +
                  std::to_string(MatchedReaders()) + ")");
}

void RawWriter::WriteInProcess(uint32_t type, std::string_view payload,
                               std::chrono::steady_clock::time_point started) {
  auto message = std::make_shared<InProcessMessage>();
  message->writer = in_process_id_;
  message->sender = participant_.sender();
  message->sequence = sequence_;
  message->type = type;
  message->payload.assign(payload);
  message->written = started;
  const InProcessSample sample = std::move(message);
  const auto readers =
      in_process_->Route(sample, /*keep=*/topic_spec_.kind == TopicKind::kLatestState);
  // As Cyclone's local delivery: a full reader holds back a keep-last writer too (on DDS only
  // remote readers cannot, topics.h writer_depth); in-process readers never die silently.
  const bool may_block = topic_spec_.kind == TopicKind::kData;
  const auto deadline = started + topic_spec_.max_blocking;
  bool throttled = false;
  bool timed_out = false;
  for (const auto& reader : *readers) {
    bool blocked = false;
    timed_out =
        reader->Add(sample, may_block, deadline, blocked) == InProcessHistory::Push::kTimedOut;
    throttled = throttled || blocked;
    if (timed_out) break;
  }
  if (throttled) {
    ++in_process_statistics_.throttle_count;
    in_process_statistics_.throttled_ns +=
        static_cast<uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                  std::chrono::steady_clock::now() - started)
                                  .count());
  }
  if (timed_out) ThrowTimedOut();
}

WriterStatistics RawWriter::Statistics() const {
  if (in_process_ != nullptr) return in_process_statistics_;
  const dds_return_t refreshed = dds_refresh_statistics(statistics_);
  if (refreshed < 0) throw WireError(Failure(topic_spec_, "writer statistics", refreshed));
  WriterStatistics result;
  if (const auto* value = dds_lookup_statistic(statistics_, "rexmit_bytes"))
    result.retransmitted_bytes = value->u.u64;
  if (const auto* value = dds_lookup_statistic(statistics_, "throttle_count"))
    result.throttle_count = value->u.u32;
  if (const auto* value = dds_lookup_statistic(statistics_, "time_throttle"))
    result.throttled_ns = value->u.u64;
  return result;
}

int RawWriter::MatchedReaders() const {
  if (in_process_ != nullptr) return in_process_->readers();
  dds_publication_matched_status_t status;
  const dds_return_t result = dds_get_publication_matched_status(writer_, &status);
  if (result < 0) throw WireError(Failure(topic_spec_, "matched readers", result));
  return static_cast<int>(status.current_count);
}

bool RawWriter::WaitForAcknowledgments(std::chrono::nanoseconds timeout) {
  if (in_process_ != nullptr) return true;
  Flush();
  const dds_return_t result = dds_wait_for_acks(writer_, timeout.count());
  if (result == DDS_RETCODE_TIMEOUT) return false;
  if (result < 0) throw WireError(Failure(topic_spec_, "waiting for acknowledgements", result));
  return true;
}

RawReader::RawReader(Participant& participant, const TopicSpec& topic, uint32_t expected_type,
                     ReaderKind kind)
    : participant_(participant),
      topic_spec_(topic),
      expected_type_(expected_type),
      hop_times_(kind == ReaderKind::kMember ? &HopCountersOf(topic.name) : nullptr),
      in_process_(participant.InProcess(topic)) {
  if (in_process_ != nullptr) {
    guard_ = dds_create_guardcondition(participant.handle());
    if (guard_ < 0) throw WireError(Failure(topic, "cannot create a guard condition", guard_));
    history_ = std::make_shared<InProcessHistory>(topic, kind, guard_);
    in_process_->AddReader(history_, /*late_joiner=*/kind == ReaderKind::kMember &&
                                         topic.kind == TopicKind::kLatestState);
    return;
  }
  try {
    topic_ = CreateTopic(participant, topic);
    subscriber_ = dds_create_subscriber(participant.handle(),
                                        PartitionQos(participant.run_id()).get(), nullptr);
    if (subscriber_ < 0) throw WireError(Failure(topic, "cannot create a subscriber", subscriber_));
    reader_ = dds_create_reader(subscriber_, topic_, ReaderQos(topic, kind).get(), nullptr);
    if (reader_ < 0) throw WireError(Failure(topic, "cannot create a reader", reader_));
    read_condition_ = dds_create_readcondition(reader_, DDS_ANY_STATE);
    if (read_condition_ < 0)
      throw WireError(Failure(topic, "cannot create a read condition", read_condition_));
    waitset_ = dds_create_waitset(participant.handle());
    if (waitset_ < 0) throw WireError(Failure(topic, "cannot create a waitset", waitset_));
    const dds_return_t attached = dds_waitset_attach(waitset_, read_condition_, 0);
    if (attached < 0) throw WireError(Failure(topic, "cannot attach to the waitset", attached));
  } catch (...) {
    Release();
    throw;
  }
}

RawReader::~RawReader() { Release(); }

void RawReader::Release() {
  if (in_process_ != nullptr) {
    in_process_->RemoveReader(history_.get());
    history_->Close();  // a writer still routing to it goes on
    dds_delete(guard_);
    return;
  }
  if (waitset_ > 0) dds_delete(waitset_);
  if (subscriber_ > 0) dds_delete(subscriber_);  // and its reader and read condition
  if (topic_ > 0) dds_delete(topic_);
}

bool RawReader::CheckSequence(dds_instance_handle_t writer, std::string_view sender,
                              uint64_t sequence) {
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

bool RawReader::Take(std::chrono::nanoseconds timeout,
                     const std::function<bool(const EnvelopeView&)>& parse) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  if (in_process_ != nullptr) return TakeInProcess(deadline, parse);
  for (;;) {
    ddsi_serdata* serdata = nullptr;
    dds_sample_info_t info;
    const dds_return_t taken = dds_takecdr(reader_, &serdata, 1, &info, DDS_ANY_STATE);
    if (taken < 0) throw WireError(Failure(topic_spec_, "dds_takecdr", taken));
    if (taken == 0) {
      const auto remaining = deadline - std::chrono::steady_clock::now();
      if (remaining <= std::chrono::nanoseconds(0)) return false;
      const dds_return_t waited =
          dds_waitset_wait(waitset_, nullptr, 0,
                           std::chrono::duration_cast<std::chrono::nanoseconds>(remaining).count());
      if (waited < 0) throw WireError(Failure(topic_spec_, "waiting for data", waited));
      continue;
    }
    const SerdataRef bytes(serdata);
    // A writer that went away leaves an invalid sample (its instance unregistered).
    if (!info.valid_data) continue;
    const std::optional<DecodedEnvelope> envelope = DecodeEnvelope(bytes.data(), bytes.size());
    if (!envelope) {
      ++stats_.truncated;
      continue;
    }
    if (envelope->run_id != participant_.run_id()) {
      ++stats_.foreign;
      continue;
    }
    if (envelope->sender.empty() || envelope->sequence == 0) {
      ++stats_.truncated;
      continue;
    }
    if (!CheckSequence(info.publication_handle, envelope->sender, envelope->sequence)) continue;
    if (envelope->payload_length != envelope->payload_size) {
      ++stats_.truncated;
      continue;
    }
    const EnvelopeView view{envelope->sender, envelope->sequence, envelope->type, envelope->payload,
                            envelope->payload_length};
    if (Deliver(view, std::chrono::nanoseconds(dds_time() - info.source_timestamp), parse))
      return true;
  }
}

bool RawReader::TakeInProcess(std::chrono::steady_clock::time_point deadline,
                              const std::function<bool(const EnvelopeView&)>& parse) {
  for (;;) {
    const InProcessSample sample = history_->Take(deadline);
    if (!sample) return false;
    // The bus carries only this run's envelopes, whole: nothing foreign or truncated.
    if (!CheckSequence(sample->writer, sample->sender, sample->sequence)) continue;
    const EnvelopeView view{sample->sender, sample->sequence, sample->type,
                            reinterpret_cast<const uint8_t*>(sample->payload.data()),
                            sample->payload.size()};
    if (Deliver(view, std::chrono::steady_clock::now() - sample->written, parse)) return true;
  }
}

bool RawReader::Deliver(const EnvelopeView& view, std::chrono::nanoseconds transit,
                        const std::function<bool(const EnvelopeView&)>& parse) {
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
    hop_times_->AddTake(transit, std::chrono::steady_clock::now() - parse_started);
  ++stats_.received;
  return true;
}

std::vector<WriterRecord> RawReader::Writers() const { return writers_; }

int RawReader::MatchedWriters() const {
  if (in_process_ != nullptr) return in_process_->writers();
  dds_subscription_matched_status_t status;
  const dds_return_t result = dds_get_subscription_matched_status(reader_, &status);
  if (result < 0) throw WireError(Failure(topic_spec_, "matched writers", result));
  return static_cast<int>(status.current_count);
}

}  // namespace unthrottle::wire
