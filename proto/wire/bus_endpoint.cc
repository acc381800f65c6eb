// The in-process transport of RawWriter and RawReader (endpoint_transport.h): the run's bus
// (in_process_bus.h), which keeps the topic's QoS.

#include <memory>
#include <string>

#include "proto/wire/endpoint_transport.h"
#include "proto/wire/error.h"

namespace unthrottle::wire {
namespace {

class BusWriter final : public WriterTransport {
 public:
  BusWriter(Participant& participant, const TopicSpec& topic, InProcessTopic& bus)
      : sender_(participant.sender()), topic_spec_(topic), bus_(bus), id_(bus.AddWriter()) {}
  ~BusWriter() override { bus_.RemoveWriter(id_); }

  bool Send(const OutgoingEnvelope& outgoing) override {
    auto message = std::make_shared<InProcessMessage>();
    message->writer = id_;
    message->sender = sender_;
    message->sequence = outgoing.sequence;
    message->type = outgoing.type;
    message->payload.assign(outgoing.payload);
    message->written = outgoing.started;
    const InProcessSample sample = std::move(message);
    const auto readers = bus_.Route(sample, /*keep=*/topic_spec_.kind == TopicKind::kLatestState);
    // As Cyclone's local delivery: a full reader holds back a keep-last writer too (on DDS
    // only remote readers cannot); in-process readers never die silently.
    const bool may_block = topic_spec_.kind == TopicKind::kData;
    const auto deadline = outgoing.started + topic_spec_.max_blocking;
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
      ++statistics_.throttle_count;
      statistics_.throttled_ns +=
          static_cast<uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                    std::chrono::steady_clock::now() - outgoing.started)
                                    .count());
    }
    return !timed_out;
  }

  void Flush() override {}  // nothing ever waits
  int MatchedReaders() const override { return bus_.readers(); }
  // A write is in its readers' histories when it returns: nothing is left to acknowledge.
  bool WaitForAcknowledgments(std::chrono::nanoseconds /*timeout*/) override { return true; }
  // Nothing is resent; throttled writes are those that waited for a full reader.
  WriterStatistics Statistics() const override { return statistics_; }

 private:
  const std::string sender_;
  const TopicSpec topic_spec_;
  InProcessTopic& bus_;
  const uint64_t id_;
  WriterStatistics statistics_;
};

class BusReader final : public ReaderTransport {
 public:
  BusReader(Participant& participant, const TopicSpec& topic, ReaderKind kind, InProcessTopic& bus)
      : run_id_(participant.run_id()),
        topic_name_(topic.name),
        participant_(participant.handle()),
        bus_(bus),
        history_(std::make_shared<InProcessHistory>(topic, kind)) {
    bus_.AddReader(history_, /*late_joiner=*/kind == ReaderKind::kMember &&
                                 topic.kind == TopicKind::kLatestState);
  }

  ~BusReader() override {
    bus_.RemoveReader(history_.get());
    history_->Close();  // a writer still routing to it goes on
    if (guard_ > 0) dds_delete(guard_);
  }

  bool Take(std::chrono::steady_clock::time_point deadline,
            const std::function<bool(const Arrival&)>& accept) override {
    for (;;) {
      const InProcessSample sample = history_->Take(deadline);
      if (!sample) return false;
      // The bus carries only this run's envelopes, whole.
      Arrival arrival;
      arrival.run_id = run_id_;
      arrival.writer = sample->writer;
      arrival.envelope = EnvelopeView{sample->sender, sample->sequence, sample->type,
                                      reinterpret_cast<const uint8_t*>(sample->payload.data()),
                                      sample->payload.size()};
      arrival.declared_payload_size = sample->payload.size();
      arrival.transit = std::chrono::steady_clock::now() - sample->written;
      if (accept(arrival)) return true;
    }
  }

  int MatchedWriters() const override { return bus_.writers(); }
  // Triggered by the history while it holds a sample, as a read condition is by a reader.
  // Made on first use: a reader nobody waits on through a WaitSet makes no DDS call per sample.
  dds_entity_t condition() const override {
    if (guard_ > 0) return guard_;
    const dds_entity_t guard = dds_create_guardcondition(participant_);
    if (guard < 0)
      throw WireError(std::string("topic ") + topic_name_ +
                      ": cannot create a guard condition: " + dds_strretcode(guard));
    guard_ = guard;
    history_->AttachGuard(guard_);
    return guard_;
  }
  dds_entity_t dds_reader() const override { return 0; }

 private:
  const std::string run_id_;
  const std::string topic_name_;
  const dds_entity_t participant_;
  InProcessTopic& bus_;
  const std::shared_ptr<InProcessHistory> history_;
  mutable dds_entity_t guard_ = 0;  // 0 until condition()
};

}  // namespace

std::unique_ptr<WriterTransport> NewBusWriter(Participant& participant, const TopicSpec& topic,
                                              InProcessTopic& bus) {
  return std::make_unique<BusWriter>(participant, topic, bus);
}

std::unique_ptr<ReaderTransport> NewBusReader(Participant& participant, const TopicSpec& topic,
                                              ReaderKind kind, InProcessTopic& bus) {
  return std::make_unique<BusReader>(participant, topic, kind, bus);
}

}  // namespace unthrottle::wire
