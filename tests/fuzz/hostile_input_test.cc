// Hostile traffic on the run's own topics against the real replay service (a thread of this
// process, over DDS): envelopes stamped with another run, envelopes that claim absurd
// payload sizes, batches of absurd counts and sizes, sample requests for absurd batch sizes.
// Each is counted in the replay's stats, none of it reaches the table, and the replay goes on
// storing and serving the good messages that follow.

#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <thread>

#include "envelope.h"
#include "proto/wire/qos.h"
#include "replay/replay_service.h"
#include "tests/replay/fake_roles.h"
#include "tests/replay/test_data.h"

namespace unthrottle::replay {
namespace {

namespace fs = std::filesystem;
using test_data::FakeActor;
using test_data::FakeLauncher;
using test_data::FakeLearner;
using test_data::MakeBatch;
using test_data::milliseconds;
using test_data::seconds;

// A writer of envelopes on the run's topics whose every field the test chooses: a participant
// of the run (it knows the run id, so discovery and the partition let it in) that lies.
class LyingWriter {
 public:
  LyingWriter(const std::string& run_id, const wire::TopicSpec& topic)
      : participant_(test_data::Options(run_id, "intruder")) {
    topic_ = dds_create_topic(participant_.handle(), &unthrottle_wire_Envelope_desc, topic.name,
                              nullptr, nullptr);
    publisher_ =
        dds_create_publisher(participant_.handle(), wire::PartitionQos(run_id).get(), nullptr);
    writer_ = dds_create_writer(publisher_, topic_, wire::WriterQos(topic).get(), nullptr);
  }
  ~LyingWriter() {
    dds_delete(publisher_);
    dds_delete(topic_);
  }
  bool Created() const { return writer_ > 0; }
  bool WaitForReader(std::chrono::nanoseconds timeout) {
    const auto deadline = test_data::Clock::now() + timeout;
    dds_publication_matched_status_t status{};
    while (test_data::Clock::now() < deadline) {
      if (dds_get_publication_matched_status(writer_, &status) == 0 && status.current_count > 0)
        return true;
      std::this_thread::sleep_for(milliseconds(5));
    }
    return false;
  }

  // One envelope: `run_id` and `payload_size` as given, the payload's real bytes.
  template <class Msg>
  void Write(const std::string& run_id, const Msg& message, uint32_t payload_size) {
    std::string payload = message.SerializeAsString();
    unthrottle_wire_Envelope envelope{};
    envelope.run_id = const_cast<char*>(run_id.c_str());
    envelope.sender = const_cast<char*>("intruder");
    envelope.sequence_number = ++sequence_;
    envelope.type = wire::MessageTypeIdOf<Msg>();
    envelope.payload_size = payload_size;
    envelope.payload._length = envelope.payload._maximum = static_cast<uint32_t>(payload.size());
    envelope.payload._buffer = reinterpret_cast<uint8_t*>(payload.data());
    ASSERT_EQ(dds_write(writer_, &envelope), DDS_RETCODE_OK);
    dds_write_flush(writer_);  // the domain batches writes
  }
  template <class Msg>
  void Write(const std::string& run_id, const Msg& message) {
    Write(run_id, message, static_cast<uint32_t>(message.ByteSizeLong()));
  }

 private:
  wire::Participant participant_;
  dds_entity_t topic_ = 0;
  dds_entity_t publisher_ = 0;
  dds_entity_t writer_ = 0;
  uint64_t sequence_ = 0;
};

class HostileInput : public ::testing::Test {
 protected:
  HostileInput()
      : config_(test_data::MakeConfig(/*capacity=*/100, /*learning_starts=*/2,
                                      /*updates_per_step=*/1.0, /*max_step_lead=*/4,
                                      /*total_steps=*/1000)),
        run_dir_(fs::temp_directory_path() /
                 ("hostile_input_test_" + std::to_string(::getpid()) + "_" +
                  ::testing::UnitTest::GetInstance()->current_test_info()->name())) {
    config_.set_run_id(test_data::UniqueRunId("hostile"));
    fs::create_directories(run_dir_);
  }
  ~HostileInput() override {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
    fs::remove_all(run_dir_);
  }

  void StartReplay() {
    participant_.emplace(test_data::Options(config_.run_id(), "replay"));
    context_.emplace(RoleContext{config_, *participant_, run_dir_, stop_});
    service_.emplace(*context_);
    thread_ = std::thread([this] { service_->Run(); });
  }

  static double Value(const msg::Stats& stats, const char* name) {
    const auto found = stats.values().find(name);
    return found == stats.values().end() ? std::nan("") : found->second;
  }

  config::RunConfig config_;
  fs::path run_dir_;
  std::atomic<bool> stop_{false};
  std::optional<wire::Participant> participant_;
  std::optional<RoleContext> context_;
  std::optional<ReplayService> service_;
  std::thread thread_;
};

TEST_F(HostileInput, EnvelopesOfAnotherRunOrAbsurdSizeAreCountedAndNeverStored) {
  StartReplay();
  LyingWriter intruder(config_.run_id(), wire::kTransitionsTopic);
  ASSERT_TRUE(intruder.Created());
  FakeActor actor(config_.run_id(), /*actor_id=*/0);
  FakeLauncher launcher(config_.run_id());
  ASSERT_TRUE(intruder.WaitForReader(seconds(10)));
  ASSERT_TRUE(actor.WaitForReplay(seconds(10)));

  // A well-formed batch, in envelopes that lie: another run's id (in this run's partition),
  // a declared payload of 4 GiB, one of a single byte.
  const msg::TransitionBatch good = MakeBatch(/*actor=*/0, /*first_step=*/1, /*count=*/3);
  intruder.Write("someone-elses-run", good);
  intruder.Write(config_.run_id(), good, /*payload_size=*/0xffffffffu);
  intruder.Write(config_.run_id(), good, /*payload_size=*/1);
  // Honest envelopes with absurd batches: four billion rows claimed, none present; 100000
  // real rows (about 5 MB) in a run of 1000 steps; a wrong observation size.
  msg::TransitionBatch claims = good;
  claims.set_count(0xffffffffu);
  claims.set_actor_steps(0xffffffffu);
  intruder.Write(config_.run_id(), claims);
  intruder.Write(config_.run_id(), MakeBatch(/*actor=*/0, /*first_step=*/1, /*count=*/100000));
  intruder.Write(config_.run_id(),
                 MakeBatch(/*actor=*/0, /*first_step=*/1, /*count=*/3, /*obs_dim=*/4096));
  // Then the real actor's batch: stored.
  actor.Send(good);

  // Writers are not ordered among each other: wait until all of it was handled.
  msg::Stats last;
  launcher.AwaitStats(
      [&](const msg::Stats& s) {
        last = s;
        return Value(s, "accepted_batches") + Value(s, "rejected_batches") +
                   Value(s, "transitions_rejected_envelopes") >=
               7;
      },
      seconds(10));
  EXPECT_EQ(Value(last, "transitions_rejected_envelopes"), 3);  // foreign, 2 x truncated
  EXPECT_EQ(Value(last, "rejected_batches"), 3);
  EXPECT_EQ(Value(last, "accepted_batches"), 1);
  EXPECT_EQ(Value(last, "inserted_total"), 3);
  EXPECT_EQ(Value(last, "size"), 3);
}

TEST_F(HostileInput, AbsurdSampleRequestsAreCountedAndTheLearnerIsStillServed) {
  StartReplay();
  FakeActor actor(config_.run_id(), /*actor_id=*/0);
  FakeLearner learner(config_.run_id());
  FakeLauncher launcher(config_.run_id());
  LyingWriter intruder(config_.run_id(), wire::kSampleRequestsTopic);
  ASSERT_TRUE(intruder.Created());
  ASSERT_TRUE(intruder.WaitForReader(seconds(10)));
  ASSERT_TRUE(actor.WaitForReplay(seconds(10)));
  ASSERT_TRUE(learner.WaitForReplay(seconds(10)));
  actor.Send(MakeBatch(/*actor=*/0, /*first_step=*/1, /*count=*/3));

  // Two billion rows (8 GB of observations alone), one more than the replay's limit, zero
  // rows, index 0, and a request of another run.
  msg::SampleRequest request;
  request.set_request_index(1);
  for (uint32_t batch_size : {0x80000000u, kMaxSampleBatchSize + 1, 0u}) {
    request.set_batch_size(batch_size);
    intruder.Write(config_.run_id(), request);
  }
  request.set_request_index(0);
  request.set_batch_size(4);
  intruder.Write(config_.run_id(), request);
  request.set_request_index(1);
  intruder.Write("someone-elses-run", request);
  learner.Request(/*index=*/1, /*batch_size=*/4);

  const auto batch = learner.Take(seconds(10));
  ASSERT_TRUE(batch) << "the learner's own request was not served";
  EXPECT_EQ(batch->request_index(), 1u);
  EXPECT_EQ(batch->batch_size(), 4u);
  EXPECT_EQ(batch->reward_size(), 4);
  EXPECT_FALSE(learner.Take(milliseconds(300))) << "a hostile request was served";
  msg::Stats last;
  launcher.AwaitStats(
      [&](const msg::Stats& s) {
        last = s;
        return Value(s, "rejected_requests") + Value(s, "requests_rejected_envelopes") >= 5;
      },
      seconds(5));
  EXPECT_EQ(Value(last, "rejected_requests"), 4);
  EXPECT_EQ(Value(last, "requests_rejected_envelopes"), 1);  // the other run's
  EXPECT_EQ(Value(last, "served"), 1);
}

}  // namespace
}  // namespace unthrottle::replay
