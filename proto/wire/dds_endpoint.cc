// The DDS transport of RawWriter and RawReader (endpoint_transport.h): Cyclone's writer and
// reader of the envelope type, with the topic's QoS (qos.h) in the run's partition.

#include <dds/ddsc/dds_statistics.h>
#include <dds/ddsi/ddsi_serdata.h>

#include <optional>
#include <string>

#include "envelope.h"
#include "proto/wire/endpoint_transport.h"
#include "proto/wire/envelope_cdr.h"
#include "proto/wire/error.h"
#include "proto/wire/qos.h"

namespace unthrottle::wire {
namespace {

std::string Failure(const TopicSpec& topic, const std::string& what, dds_return_t code) {
  return std::string("topic ") + topic.name + ": " + what + ": " + dds_strretcode(code);
}

// A DDS entity deleted with its owner (and with it, its children). 0 until set.
class OwnedEntity {
 public:
  OwnedEntity() = default;
  ~OwnedEntity() {
    if (handle_ > 0) dds_delete(handle_);
  }
  OwnedEntity(const OwnedEntity&) = delete;
  OwnedEntity& operator=(const OwnedEntity&) = delete;
  // Takes `handle` from a dds_create_* call; throws WireError naming `what` if it failed.
  void Set(dds_entity_t handle, const TopicSpec& topic, const char* what) {
    if (handle < 0) throw WireError(Failure(topic, std::string("cannot create ") + what, handle));
    handle_ = handle;
  }
  dds_entity_t get() const { return handle_; }

 private:
  dds_entity_t handle_ = 0;
};

dds_entity_t CreateTopic(const Participant& participant, const TopicSpec& topic) {
  return dds_create_topic(participant.handle(), &unthrottle_wire_Envelope_desc, topic.name,
                          /*qos=*/nullptr, /*listener=*/nullptr);
}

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

class DdsWriter final : public WriterTransport {
 public:
  DdsWriter(Participant& participant, const TopicSpec& topic)
      : participant_(participant), topic_spec_(topic) {
    topic_.Set(CreateTopic(participant, topic), topic, "the DDS topic");
    publisher_.Set(dds_create_publisher(participant.handle(),
                                        PartitionQos(participant.run_id()).get(), nullptr),
                   topic, "a publisher");
    writer_ = dds_create_writer(publisher_.get(), topic_.get(), WriterQos(topic).get(), nullptr);
    if (writer_ < 0) throw WireError(Failure(topic, "cannot create a writer", writer_));
    statistics_ = dds_create_statistics(writer_);
    if (statistics_ == nullptr)
      throw WireError(std::string("topic ") + topic.name + ": no writer statistics");
  }

  ~DdsWriter() override {
    dds_delete_statistics(statistics_);
    // What Send left queued goes out; Cyclone lingers to deliver what is unacknowledged when
    // the publisher (and its writer) goes.
    Flush();
  }

  bool Send(const OutgoingEnvelope& outgoing) override {
    unthrottle_wire_Envelope envelope{};
    // Cyclone only reads the sample; the casts drop const for its C struct.
    envelope.run_id = const_cast<char*>(participant_.run_id().c_str());
    envelope.sender = const_cast<char*>(participant_.sender().c_str());
    envelope.sequence_number = outgoing.sequence;
    envelope.type = outgoing.type;
    envelope.payload_size = static_cast<uint32_t>(outgoing.payload.size());
    envelope.payload._maximum = envelope.payload_size;
    envelope.payload._length = envelope.payload_size;
    envelope.payload._buffer =
        reinterpret_cast<uint8_t*>(const_cast<char*>(outgoing.payload.data()));
    envelope.payload._release = false;
    const dds_return_t result = dds_write(writer_, &envelope);
    if (result == DDS_RETCODE_TIMEOUT) return false;
    if (result < 0) throw WireError(Failure(topic_spec_, "dds_write", result));
    return true;
  }

  // The domain batches writes (DomainConfig sets Internal/WriteBatch), so dds_write only
  // queues the datagram; dds_write_flush sends it.
  void Flush() override { dds_write_flush(writer_); }

  int MatchedReaders() const override {
    dds_publication_matched_status_t status;
    const dds_return_t result = dds_get_publication_matched_status(writer_, &status);
    if (result < 0) throw WireError(Failure(topic_spec_, "matched readers", result));
    return static_cast<int>(status.current_count);
  }

  bool WaitForAcknowledgments(std::chrono::nanoseconds timeout) override {
    Flush();
    const dds_return_t result = dds_wait_for_acks(writer_, timeout.count());
    if (result == DDS_RETCODE_TIMEOUT) return false;
    if (result < 0) throw WireError(Failure(topic_spec_, "waiting for acknowledgements", result));
    return true;
  }

  WriterStatistics Statistics() const override {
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

 private:
  Participant& participant_;
  const TopicSpec topic_spec_;
  // Deleted in reverse: the publisher (and its writer), then the topic.
  OwnedEntity topic_;
  OwnedEntity publisher_;
  dds_entity_t writer_ = 0;  // the publisher's child
  struct dds_statistics* statistics_ = nullptr;
};

class DdsReader final : public ReaderTransport {
 public:
  DdsReader(Participant& participant, const TopicSpec& topic, ReaderKind kind)
      : topic_spec_(topic) {
    topic_.Set(CreateTopic(participant, topic), topic, "the DDS topic");
    subscriber_.Set(dds_create_subscriber(participant.handle(),
                                          PartitionQos(participant.run_id()).get(), nullptr),
                    topic, "a subscriber");
    reader_ =
        dds_create_reader(subscriber_.get(), topic_.get(), ReaderQos(topic, kind).get(), nullptr);
    if (reader_ < 0) throw WireError(Failure(topic, "cannot create a reader", reader_));
    read_condition_ = dds_create_readcondition(reader_, DDS_ANY_STATE);
    if (read_condition_ < 0)
      throw WireError(Failure(topic, "cannot create a read condition", read_condition_));
    waitset_.Set(dds_create_waitset(participant.handle()), topic, "a waitset");
    const dds_return_t attached = dds_waitset_attach(waitset_.get(), read_condition_, 0);
    if (attached < 0) throw WireError(Failure(topic, "cannot attach to the waitset", attached));
  }

  bool Take(std::chrono::steady_clock::time_point deadline,
            const std::function<bool(const Arrival&)>& accept) override {
    for (;;) {
      ddsi_serdata* serdata = nullptr;
      dds_sample_info_t info;
      const dds_return_t taken = dds_takecdr(reader_, &serdata, 1, &info, DDS_ANY_STATE);
      if (taken < 0) throw WireError(Failure(topic_spec_, "dds_takecdr", taken));
      if (taken == 0) {
        const auto remaining = deadline - std::chrono::steady_clock::now();
        if (remaining <= std::chrono::nanoseconds(0)) return false;
        const dds_return_t waited = dds_waitset_wait(
            waitset_.get(), nullptr, 0,
            std::chrono::duration_cast<std::chrono::nanoseconds>(remaining).count());
        if (waited < 0) throw WireError(Failure(topic_spec_, "waiting for data", waited));
        continue;
      }
      const SerdataRef bytes(serdata);
      // A writer that went away leaves an invalid sample (its instance unregistered).
      if (!info.valid_data) continue;
      Arrival arrival;
      arrival.writer = info.publication_handle;
      arrival.transit = std::chrono::nanoseconds(dds_time() - info.source_timestamp);
      const std::optional<DecodedEnvelope> envelope = DecodeEnvelope(bytes.data(), bytes.size());
      if (envelope) {
        arrival.run_id = envelope->run_id;
        arrival.envelope = EnvelopeView{envelope->sender, envelope->sequence, envelope->type,
                                        envelope->payload, envelope->payload_length};
        arrival.declared_payload_size = envelope->payload_size;
      } else {
        arrival.decoded = false;
      }
      if (accept(arrival)) return true;
    }
  }

  int MatchedWriters() const override {
    dds_subscription_matched_status_t status;
    const dds_return_t result = dds_get_subscription_matched_status(reader_, &status);
    if (result < 0) throw WireError(Failure(topic_spec_, "matched writers", result));
    return static_cast<int>(status.current_count);
  }

  dds_entity_t condition() const override { return read_condition_; }
  dds_entity_t dds_reader() const override { return reader_; }

 private:
  const TopicSpec topic_spec_;
  // Deleted in reverse: the waitset, the subscriber (and its reader and read condition), the
  // topic.
  OwnedEntity topic_;
  OwnedEntity subscriber_;
  OwnedEntity waitset_;
  dds_entity_t reader_ = 0;          // the subscriber's child
  dds_entity_t read_condition_ = 0;  // the reader's child
};

}  // namespace

std::unique_ptr<WriterTransport> NewDdsWriter(Participant& participant, const TopicSpec& topic) {
  return std::make_unique<DdsWriter>(participant, topic);
}

std::unique_ptr<ReaderTransport> NewDdsReader(Participant& participant, const TopicSpec& topic,
                                              ReaderKind kind) {
  return std::make_unique<DdsReader>(participant, topic, kind);
}

}  // namespace unthrottle::wire
