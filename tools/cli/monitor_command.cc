#include "tools/cli/monitor_command.h"

#include <google/protobuf/util/json_util.h>

#include <chrono>
#include <iostream>
#include <thread>

#include "proto/wire/pubsub.h"
#include "proto/wire/topics.h"
#include "unthrottle/messages.pb.h"

namespace unthrottle::tools {
namespace {

template <class Msg>
void PrintAll(const char* topic, wire::Subscriber<Msg>& subscriber) {
  google::protobuf::util::JsonPrintOptions json;
  json.preserve_proto_field_names = true;
  while (auto received = subscriber.Poll()) {
    std::string body;
    google::protobuf::util::MessageToJsonString(received->message, &body, json);
    std::cout << "{\"topic\":\"" << topic << "\",\"sender\":\"" << received->sender
              << "\",\"sequence\":" << received->sequence << ",\"message\":" << body << "}\n";
  }
}

}  // namespace

void AddMonitorOptions(CLI::App& command, MonitorOptions& options) {
  command.add_option("--run-id", options.run_id, "the run to watch (see its run_info.txt)")
      ->required();
  command.add_option("--profile", options.profile, "DDS profile of the run")
      ->capture_default_str();
  command.add_option("--peer", options.peers, "unicast peer (multi-host profiles)");
  command.add_option("--domain", options.domain_id, "DDS domain id of the run")
      ->capture_default_str();
  command.add_option("--duration", options.duration_s, "stop after this many seconds (0: never)");
}

int RunMonitorCommand(const MonitorOptions& options, const std::atomic<bool>& interrupt) {
  wire::ParticipantOptions participant_options;
  participant_options.run_id = options.run_id;
  participant_options.sender = "monitor";
  participant_options.profile = options.profile;
  participant_options.peers = options.peers;
  participant_options.domain_id = options.domain_id;
  wire::Participant participant(participant_options);
  wire::Subscriber<msg::Stats> stats(participant, wire::kStatsTopic);
  wire::Subscriber<msg::EpisodeSummary> episodes(participant, wire::kEpisodesTopic);
  wire::Subscriber<msg::EvalResult> results(participant, wire::kEvalResultsTopic);
  wire::Subscriber<msg::Control> control(participant, wire::kControlTopic);
  const auto started = std::chrono::steady_clock::now();
  while (!interrupt) {
    if (options.duration_s > 0 &&
        std::chrono::steady_clock::now() - started > std::chrono::duration<double>(options.duration_s))
      break;
    PrintAll("stats", stats);
    PrintAll("episodes", episodes);
    PrintAll("eval_results", results);
    PrintAll("control", control);
    std::cout.flush();
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return 0;
}

}  // namespace unthrottle::tools
