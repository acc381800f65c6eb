// Bad envelopes, injected with a hand-made DDS writer beside the typed layer: each is
// rejected and counted, and the subscriber goes on receiving good messages.

#include <gtest/gtest.h>

#include "envelope.h"
#include "proto/wire/pubsub.h"
#include "proto/wire/qos.h"
#include "proto/wire/topics.h"
#include "tests/wire/fixtures.h"

namespace unthrottle::wire {
namespace {

using std::chrono::seconds;
using testing::Options;
using testing::ToyBatch;
using testing::UniqueRunId;

// A DDS writer of envelopes whose every field the test chooses.
class HandMadeWriter {
 public:
  HandMadeWriter(const Participant& participant, const TopicSpec& topic, std::string sender)
      : sender_(std::move(sender)) {
    topic_ = dds_create_topic(participant.handle(), &unthrottle_wire_Envelope_desc, topic.name,
                              nullptr, nullptr);
    publisher_ = dds_create_publisher(participant.handle(),
                                      PartitionQos(participant.run_id()).get(), nullptr);
    writer_ = dds_create_writer(publisher_, topic_, WriterQos(topic).get(), nullptr);
    EXPECT_GT(writer_, 0) << dds_strretcode(writer_);
  }
  ~HandMadeWriter() {
    dds_delete(publisher_);
    dds_delete(topic_);
  }

  void Write(const std::string& run_id, uint64_t sequence, uint32_t type, std::string payload,
             uint32_t payload_size) {
    unthrottle_wire_Envelope envelope{};
    envelope.run_id = const_cast<char*>(run_id.c_str());
    envelope.sender = const_cast<char*>(sender_.c_str());
    envelope.sequence_number = sequence;
    envelope.type = type;
    envelope.payload_size = payload_size;
    envelope.payload._length = envelope.payload._maximum = static_cast<uint32_t>(payload.size());
    envelope.payload._buffer = reinterpret_cast<uint8_t*>(payload.data());
    ASSERT_EQ(dds_write(writer_, &envelope), DDS_RETCODE_OK);
    dds_write_flush(writer_);  // the domain batches writes
  }
  // A well-formed envelope of `message` in `run_id`.
  template <class Msg>
  void WriteMessage(const std::string& run_id, uint64_t sequence, const Msg& message) {
    const std::string payload = message.SerializeAsString();
    Write(run_id, sequence, MessageTypeIdOf<Msg>(), payload, static_cast<uint32_t>(payload.size()));
  }

 private:
  std::string sender_;
  dds_entity_t topic_ = 0;
  dds_entity_t publisher_ = 0;
  dds_entity_t writer_ = 0;
};

class Rejection : public ::testing::Test {
 protected:
  // The next message must be `expected`: the subscriber survived what came before.
  void ExpectReceives(const msg::TransitionBatch& expected) {
    auto received = subscriber_.Take(seconds(2));
    ASSERT_TRUE(received);
    EXPECT_EQ(received->message.SerializeAsString(), expected.SerializeAsString());
  }

  const std::string run_ = UniqueRunId("reject");
  Participant participant_{Options(run_, "replay")};
  Subscriber<msg::TransitionBatch> subscriber_{participant_, kTransitionsTopic};
  HandMadeWriter writer_{participant_, kTransitionsTopic, "actor/0"};
  const uint32_t batch_type_ = MessageTypeIdOf<msg::TransitionBatch>();
};

TEST_F(Rejection, RejectsPayloadThatDoesNotParse) {
  // A varint of eleven continuation bytes: no protobuf parser accepts it.
  const std::string garbage(11, '\xff');
  writer_.Write(run_, 1, batch_type_, garbage, static_cast<uint32_t>(garbage.size()));
  writer_.WriteMessage(run_, 2, ToyBatch(2, 3));
  ExpectReceives(ToyBatch(2, 3));
  EXPECT_EQ(subscriber_.stats().malformed, 1u);
  EXPECT_EQ(subscriber_.stats().received, 1u);
  EXPECT_EQ(subscriber_.stats().gaps, 0u) << "a rejected envelope is not a lost one";
}

TEST_F(Rejection, RejectsEnvelopeOfAnotherMessageType) {
  msg::Credit credit;
  credit.set_max_actor_steps(5);
  writer_.WriteMessage(run_, 1, credit);
  writer_.WriteMessage(run_, 2, ToyBatch(2, 1));
  ExpectReceives(ToyBatch(2, 1));
  EXPECT_EQ(subscriber_.stats().wrong_type, 1u);
  EXPECT_EQ(subscriber_.stats().received, 1u);
}

TEST_F(Rejection, RejectsTruncatedEnvelopes) {
  const std::string whole = ToyBatch(1, 4).SerializeAsString();
  const auto size = static_cast<uint32_t>(whole.size());
  // Cut in the middle of a packed field, and cut after the first fields: the second still
  // parses as a TransitionBatch, only the declared size gives it away.
  writer_.Write(run_, 1, batch_type_, whole.substr(0, whole.size() / 2), size);
  msg::TransitionBatch prefix;
  prefix.set_actor_id(1);
  prefix.set_obs_dim(2);
  const std::string fields = prefix.SerializeAsString();
  ASSERT_TRUE(msg::TransitionBatch().ParseFromString(fields));
  writer_.Write(run_, 2, batch_type_, fields, size);
  // No sequence number, and no sender: not an envelope any writer of ours makes.
  writer_.Write(run_, 0, batch_type_, whole, size);
  HandMadeWriter anonymous(participant_, kTransitionsTopic, "");
  anonymous.Write(run_, 1, batch_type_, whole, size);
  writer_.WriteMessage(run_, 3, ToyBatch(3, 2));
  ExpectReceives(ToyBatch(3, 2));
  EXPECT_EQ(subscriber_.stats().truncated, 4u);
  EXPECT_EQ(subscriber_.stats().malformed, 0u);
  EXPECT_EQ(subscriber_.stats().received, 1u);
}

TEST_F(Rejection, CountsEnvelopesStampedWithAnotherRun) {
  writer_.WriteMessage("someone-elses-run", 1, ToyBatch(1, 1));
  writer_.WriteMessage(run_, 1, ToyBatch(2, 1));
  ExpectReceives(ToyBatch(2, 1));
  EXPECT_EQ(subscriber_.stats().foreign, 1u);
}

TEST_F(Rejection, CountsGapsPerWriterAndRejectsDuplicates) {
  HandMadeWriter other(participant_, kTransitionsTopic, "actor/1");
  for (uint64_t sequence : {1, 2, 5, 6})
    writer_.WriteMessage(run_, sequence, ToyBatch(sequence, 1));
  for (uint64_t sequence : {1, 2, 3}) other.WriteMessage(run_, sequence, ToyBatch(sequence, 1));
  writer_.WriteMessage(run_, 6, ToyBatch(6, 1));  // a replay of the last one
  writer_.WriteMessage(run_, 7, ToyBatch(7, 1));
  int received = 0;
  while (subscriber_.Take(std::chrono::milliseconds(300))) ++received;
  EXPECT_EQ(received, 8);
  EXPECT_EQ(subscriber_.stats().gaps, 2u);
  EXPECT_EQ(subscriber_.stats().duplicates, 1u);
  const std::vector<WriterRecord> writers = subscriber_.Writers();
  ASSERT_EQ(writers.size(), 2u);
  EXPECT_EQ(writers[0].sender, "actor/0");
  EXPECT_EQ(writers[0].gaps, 2u);
  EXPECT_EQ(writers[0].last_sequence, 7u);
  EXPECT_EQ(writers[1].sender, "actor/1");
  EXPECT_EQ(writers[1].gaps, 0u);
}

}  // namespace
}  // namespace unthrottle::wire
