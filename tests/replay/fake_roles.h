#pragma once
// The replay's counterparts for the service tests: an actor that sends the test's batches and
// follows its credit, a learner that requests and collects sample batches, and a launcher
// that sends Control and reads the replay's stats. Each is used by one thread.

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <optional>
#include <string>
#include <vector>

#include "proto/wire/participant.h"
#include "proto/wire/pubsub.h"
#include "proto/wire/topics.h"
#include "unthrottle/messages.pb.h"

namespace unthrottle::replay::test_data {

using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;
using std::chrono::seconds;

inline std::string UniqueRunId(const std::string& tag) {
  static std::atomic<int> counter{0};
  return "replay-" + tag + "-" + std::to_string(::getpid()) + "-" + std::to_string(counter++);
}

inline wire::ParticipantOptions Options(const std::string& run_id, const std::string& sender) {
  wire::ParticipantOptions options;
  options.run_id = run_id;
  options.sender = sender;
  return options;
}

class FakeActor {
 public:
  FakeActor(const std::string& run_id, uint32_t actor_id)
      : actor_id_(actor_id),
        participant_(Options(run_id, "actor/" + std::to_string(actor_id))),
        transitions_(participant_, wire::kTransitionsTopic),
        credit_(participant_, wire::kCreditTopic) {}

  bool WaitForReplay(std::chrono::nanoseconds timeout) {
    return wire::WaitForMatched(transitions_, 1, timeout);
  }
  void Send(const msg::TransitionBatch& batch) { transitions_.Publish(batch); }

  // Takes credit messages until one for this actor satisfies `done`, at most `timeout`;
  // returns the latest credit for this actor then (or the latest seen on timeout).
  template <class Done>
  std::optional<msg::Credit> AwaitCredit(Done done, std::chrono::nanoseconds timeout) {
    const auto deadline = Clock::now() + timeout;
    if (latest_ && done(*latest_)) return latest_;
    while (Clock::now() < deadline) {
      auto received = credit_.Take(milliseconds(20));
      if (!received || received->message.actor_id() != actor_id_) continue;
      latest_ = received->message;
      if (done(*latest_)) return latest_;
    }
    return std::nullopt;
  }

 private:
  uint32_t actor_id_;
  wire::Participant participant_;
  wire::Publisher<msg::TransitionBatch> transitions_;
  wire::Subscriber<msg::Credit> credit_;
  std::optional<msg::Credit> latest_;
};

class FakeLearner {
 public:
  explicit FakeLearner(const std::string& run_id)
      : participant_(Options(run_id, "learner")),
        requests_(participant_, wire::kSampleRequestsTopic),
        batches_(participant_, wire::kSampleBatchesTopic) {}

  bool WaitForReplay(std::chrono::nanoseconds timeout) {
    return wire::WaitForMatched(requests_, 1, timeout);
  }
  void Request(uint64_t index, uint32_t batch_size) {
    msg::SampleRequest request;
    request.set_request_index(index);
    request.set_batch_size(batch_size);
    requests_.Publish(request);
  }
  std::optional<msg::SampleBatch> Take(std::chrono::nanoseconds timeout) {
    auto received = batches_.Take(timeout);
    if (!received) return std::nullopt;
    return received->message;
  }

 private:
  wire::Participant participant_;
  wire::Publisher<msg::SampleRequest> requests_;
  wire::Subscriber<msg::SampleBatch> batches_;
};

class FakeLauncher {
 public:
  explicit FakeLauncher(const std::string& run_id)
      : participant_(Options(run_id, "launcher")),
        control_(participant_, wire::kControlTopic),
        stats_(participant_, wire::kStatsTopic) {}

  bool WaitForReplay(std::chrono::nanoseconds timeout) {
    return wire::WaitForMatched(control_, 1, timeout);
  }
  void Send(msg::Control::Command command) {
    msg::Control control;
    control.set_command(command);
    control_.Publish(control);
  }
  // Takes the replay's stats until one satisfies `done`, at most `timeout`.
  template <class Done>
  std::optional<msg::Stats> AwaitStats(Done done, std::chrono::nanoseconds timeout) {
    const auto deadline = Clock::now() + timeout;
    while (Clock::now() < deadline) {
      auto received = stats_.Take(milliseconds(50));
      if (received && received->message.role() == "replay" && done(received->message))
        return received->message;
    }
    return std::nullopt;
  }

 private:
  wire::Participant participant_;
  wire::Publisher<msg::Control> control_;
  wire::Subscriber<msg::Stats> stats_;
};

}  // namespace unthrottle::replay::test_data
