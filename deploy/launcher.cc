#include "deploy/launcher.h"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <google/protobuf/util/json_util.h>

#include <chrono>
#include <fstream>
#include <map>

#include "common/run_config.h"
#include "deploy/role_host.h"
#include "deploy/run_folder.h"
#include "proto/wire/pubsub.h"
#include "proto/wire/topics.h"

namespace unthrottle::deploy {
namespace {

using Clock = std::chrono::steady_clock;

std::filesystem::path DefaultBinDir() {
  std::error_code error;
  const auto self = std::filesystem::read_symlink("/proc/self/exe", error);
  return error ? std::filesystem::path(".") : self.parent_path();
}

}  // namespace

RunOutcome LaunchRun(const LaunchOptions& options) {
  const config::RunConfig config = ResolveRunConfig(options.config);
  RunOutcome outcome;
  outcome.run_id = config.run_id();
  outcome.run_dir = options.run_dir.empty()
                        ? std::filesystem::path(config.output_dir()) / config.run_id()
                        : options.run_dir;
  PrepareRunFolder(config, outcome.run_dir);

  wire::ParticipantOptions participant_options;
  participant_options.run_id = config.run_id();
  participant_options.sender = "launcher";
  participant_options.profile = config.dds().profile();
  participant_options.peers.assign(config.dds().peers().begin(), config.dds().peers().end());
  participant_options.domain_id = config.dds().domain_id();
  wire::Participant participant(participant_options);
  wire::Subscriber<msg::EvalResult> results(participant, wire::kEvalResultsTopic);
  wire::Subscriber<msg::EpisodeSummary> episodes(participant, wire::kEpisodesTopic);
  wire::Subscriber<msg::Stats> stats(participant, wire::kStatsTopic);
  wire::Publisher<msg::Control> control(participant, wire::kControlTopic);
  // Every role's stats, as they came, so that a finished run can be read back (ratios, waits,
  // rejected batches, gaps).
  std::ofstream stats_log(outcome.run_dir / "stats.jsonl");
  google::protobuf::util::JsonPrintOptions json;
  json.preserve_proto_field_names = true;
  auto drain_stats = [&] {
    while (auto received = stats.Poll()) {
      std::string body;
      google::protobuf::util::MessageToJsonString(received->message, &body, json);
      stats_log << "{\"sender\":\"" << received->sender << "\",\"stats\":" << body << "}\n";
      outcome.final_stats[received->sender] = std::move(received->message);
    }
  };

  const HostSetup setup{config, outcome.run_dir,
                        options.bin_dir.empty() ? DefaultBinDir() : options.bin_dir,
                        options.max_actor_restarts};
  std::unique_ptr<RoleHost> host =
      config.mode() == "process" ? MakeProcessHost(setup) : MakeEmbeddedHost(setup);

  const auto started = Clock::now();
  RunProgress progress;
  progress.run_id = config.run_id();
  progress.total_steps = config.total_steps();
  std::map<uint32_t, uint64_t> steps_by_actor;
  auto report = [&] {
    progress.elapsed_s = std::chrono::duration<double>(Clock::now() - started).count();
    progress.env_steps = 0;
    for (const auto& [actor, steps] : steps_by_actor) progress.env_steps += steps;
    if (progress.last_eval && progress.last_eval->final()) progress.env_steps = config.total_steps();
    progress.steps_per_s = progress.elapsed_s > 0 ? progress.env_steps / progress.elapsed_s : 0;
    if (options.on_progress) options.on_progress(progress);
  };

  auto stop_roles = [&](const char* reason) {
    msg::Control stop;
    stop.set_command(msg::Control::COMMAND_STOP);
    stop.set_reason(reason);
    try {
      control.Publish(stop);
    } catch (const std::exception& error) {
      spdlog::warn("launcher: could not publish STOP: {}", error.what());
    }
    host->Stop(/*grace_s=*/10.0);
  };

  try {
    host->Start();
    auto last_report = Clock::now();
    bool final_seen = false;
    while (!final_seen) {
      if (options.interrupt && options.interrupt->load()) break;
      if (auto result = results.Take(std::chrono::milliseconds(100))) {
        outcome.curve.push_back(result->message);
        progress.last_eval = result->message;
        final_seen = result->message.final();
        report();
        last_report = Clock::now();
      }
      while (auto episode = episodes.Poll()) {
        uint64_t& steps = steps_by_actor[episode->message.actor_id()];
        steps = std::max<uint64_t>(steps, episode->message.total_steps());
      }
      drain_stats();
      host->Check();
      if (Clock::now() - last_report > std::chrono::seconds(1)) {
        report();
        last_report = Clock::now();
      }
    }
    outcome.completed = final_seen;
    stop_roles(final_seen ? "run complete" : "interrupted");
    drain_stats();
  } catch (...) {
    stop_roles("a role failed");
    throw;
  }
  outcome.actor_restarts = host->actor_restarts();
  outcome.wall_s = std::chrono::duration<double>(Clock::now() - started).count();
  return outcome;
}

}  // namespace unthrottle::deploy
