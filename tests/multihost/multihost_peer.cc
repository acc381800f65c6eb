// The test's own process inside a test namespace (tests/multihost): what the launcher does
// for a run whose roles were started by hand, and the two ends of a marked exchange. Talks to
// the test through its stdout, one line per event; exit status 0 when its part went as
// expected.
//
//   multihost_peer stop-after-final CONFIG SECONDS
//       joins the run of the resolved CONFIG (its profile and peers), waits for the final
//       EvalResult (at most SECONDS), prints "final STEP", publishes Control STOP and waits
//       for every role to acknowledge it; then prints "stats ROLE NAME=VALUE ..." with the
//       last stats of the replay and of the learner
//   multihost_peer send PROFILE RUN MARKER COUNT PEER...
//       publishes COUNT Control messages with reason MARKER on `marked` once a reader
//       matched; prints "sent COUNT" once all are acknowledged
//   multihost_peer receive PROFILE RUN MARKER COUNT PEER...
//       prints "ready" once a writer matched, then "received COUNT" once COUNT messages with
//       reason MARKER arrived (at most 20 s)

#include <chrono>
#include <cstdio>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include "common/run_config.h"
#include "proto/wire/pubsub.h"
#include "proto/wire/topics.h"
#include "unthrottle/messages.pb.h"

namespace unthrottle::multihost {
namespace {

using std::chrono::seconds;

constexpr wire::TopicSpec kMarkedTopic{"marked", wire::TopicKind::kData};
constexpr auto kMatchTimeout = seconds(20);

void Say(const std::string& line) {
  std::printf("%s\n", line.c_str());
  std::fflush(stdout);
}

int StopAfterFinal(const std::string& config_path, double wait_s) {
  const config::RunConfig config = LoadRunConfig(config_path);
  wire::ParticipantOptions options;
  options.run_id = config.run_id();
  options.sender = "launcher";
  options.profile = config.dds().profile();
  options.peers.assign(config.dds().peers().begin(), config.dds().peers().end());
  options.domain_id = config.dds().domain_id();
  wire::Participant participant(options);
  wire::Subscriber<msg::EvalResult> results(participant, wire::kEvalResultsTopic);
  wire::Publisher<msg::Control> control(participant, wire::kControlTopic);
  wire::Subscriber<msg::Stats> stats(participant, wire::kStatsTopic);
  std::map<std::string, msg::Stats> last_stats;
  auto take_stats = [&] {
    while (auto received = stats.Poll()) last_stats[received->message.role()] = received->message;
  };
  Say("waiting");
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(wait_s);
  for (;;) {
    if (std::chrono::steady_clock::now() >= deadline) return 3;
    take_stats();
    auto result = results.Take(std::chrono::milliseconds(100));
    if (!result || !result->message.final()) continue;
    Say("final " + std::to_string(result->message.env_step()));
    break;
  }
  msg::Control stop;
  stop.set_command(msg::Control::COMMAND_STOP);
  stop.set_reason("run complete");
  control.Publish(stop);
  const bool acknowledged = control.WaitForAcknowledgments(seconds(10));
  // The roles publish their last stats on the way out.
  const auto stats_deadline = std::chrono::steady_clock::now() + seconds(2);
  while (std::chrono::steady_clock::now() < stats_deadline) {
    take_stats();
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  for (const char* role : {"replay", "learner"}) {
    std::string line = std::string("stats ") + role;
    for (const auto& [name, value] : last_stats[role].values())
      line += " " + name + "=" + std::to_string(static_cast<int64_t>(value));
    Say(line);
  }
  return acknowledged ? 0 : 4;
}

wire::ParticipantOptions MarkedOptions(const std::string& profile, const std::string& run,
                                       const std::string& sender,
                                       const std::vector<std::string>& peers) {
  wire::ParticipantOptions options;
  options.run_id = run;
  options.sender = sender;
  options.profile = profile;
  options.peers = peers;
  return options;
}

int Send(const wire::ParticipantOptions& options, const std::string& marker, int count) {
  wire::Participant participant(options);
  wire::Publisher<msg::Control> publisher(participant, kMarkedTopic);
  if (!wire::WaitForMatched(publisher, 1, kMatchTimeout)) return 2;
  msg::Control message;
  message.set_reason(marker);
  for (int i = 0; i < count; ++i) publisher.Publish(message);
  if (!publisher.WaitForAcknowledgments(seconds(20))) return 3;
  Say("sent " + std::to_string(count));
  return 0;
}

int Receive(const wire::ParticipantOptions& options, const std::string& marker, int count) {
  wire::Participant participant(options);
  wire::Subscriber<msg::Control> subscriber(participant, kMarkedTopic);
  if (!wire::WaitForMatched(subscriber, 1, kMatchTimeout)) return 2;
  Say("ready");
  int received = 0;
  const auto deadline = std::chrono::steady_clock::now() + seconds(20);
  while (received < count && std::chrono::steady_clock::now() < deadline) {
    auto message = subscriber.Take(std::chrono::milliseconds(100));
    if (message && message->message.reason() == marker) ++received;
  }
  Say("received " + std::to_string(received));
  return received == count ? 0 : 3;
}

int Main(const std::vector<std::string>& args) {
  if (args.size() == 3 && args[0] == "stop-after-final")
    return StopAfterFinal(args[1], std::stod(args[2]));
  if (args.size() >= 6 && (args[0] == "send" || args[0] == "receive")) {
    const std::vector<std::string> peers(args.begin() + 5, args.end());
    const wire::ParticipantOptions options =
        MarkedOptions(args[1], args[2], "capture-" + args[0], peers);
    const int count = std::stoi(args[4]);
    return args[0] == "send" ? Send(options, args[3], count) : Receive(options, args[3], count);
  }
  std::fprintf(stderr, "usage: see the top of tests/multihost/multihost_peer.cc\n");
  return 64;
}

}  // namespace
}  // namespace unthrottle::multihost

int main(int argc, char** argv) {
  try {
    return unthrottle::multihost::Main({argv + 1, argv + argc});
  } catch (const std::exception& error) {
    std::fprintf(stderr, "multihost_peer: %s\n", error.what());
    return 1;
  }
}
