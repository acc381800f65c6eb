#include "deploy/launcher.h"

#include <google/protobuf/util/json_util.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <iomanip>
#include <map>
#include <optional>
#include <set>
#include <sstream>

#include "common/actor_step_tally.h"
#include "common/json_text.h"
#include "common/role_name.h"
#include "common/run_config.h"
#include "common/run_participant.h"
#include "common/run_protocol.h"
#include "common/seconds.h"
#include "common/this_binary.h"
#include "deploy/curve_file.h"
#include "deploy/role_host.h"
#include "deploy/run_folder.h"
#include "deploy/serial_host.h"
#include "deploy/tensorboard/run_recorder.h"
#include "learner/checkpoint_file.h"
#include "proto/unthrottle/stats_keys.h"
#include "proto/wire/pubsub.h"
#include "proto/wire/topics.h"
#include "replay/snapshot.h"

namespace unthrottle::deploy {
namespace {

using Clock = std::chrono::steady_clock;

// A role that exits cleanly mid-run is judged this long after: a cut may be on its way.
constexpr std::chrono::seconds kCleanExitGrace{5};
// How long a suspend may take: the learner's next update, evaluations, snapshots, state.
constexpr std::chrono::seconds kSuspendTimeout{90};
// How long a run waits after its final result for scheduled evaluations that were missed
// (three of the learner's republishing intervals).
constexpr std::chrono::seconds kMissingEvaluationsWait{15};

// What a restarted role continues from, for the fault report.
std::string RestartAction(const std::string& role, const std::filesystem::path& run_dir) {
  const std::optional<RoleName> name = RoleName::Parse(role);
  switch (name ? name->kind() : RoleKind::kActor) {
    case RoleKind::kLearner: {
      const auto checkpoint = learner::NewestCheckpoint(run_dir);
      return checkpoint ? "restarted from " + checkpoint->filename().string()
                        : "restarted from the start (no checkpoint yet)";
    }
    case RoleKind::kReplay: {
      const auto snapshots = replay::CompleteSnapshots(replay::SnapshotsDir(run_dir));
      return snapshots.empty() ? "restarted empty (no snapshot yet); actors send again"
                               : "restarted from " + snapshots.front().filename().string() +
                                     "; actors send again what it lacks";
    }
    case RoleKind::kEvaluator:
      return "restarted after " + std::to_string(ReadCurve(run_dir / "curve.csv").rows.size()) +
             " curve rows";
    case RoleKind::kActor:
      break;
  }
  return "restarted from the replay's credit";
}

// The run's watch loop and its bookkeeping.
class Launch {
 public:
  Launch(const LaunchOptions& options, const config::RunConfig& config, RunOutcome& outcome)
      : options_(options),
        config_(config),
        outcome_(outcome),
        participant_(RunParticipant(config, "launcher")),
        results_(participant_, wire::kEvalResultsTopic),
        episodes_(participant_, wire::kEpisodesTopic),
        stats_(participant_, wire::kStatsTopic),
        control_in_(participant_, wire::kControlTopic),
        control_(participant_, wire::kControlTopic),
        stats_log_(outcome.run_dir / "stats.jsonl", std::ios::app),
        faults_log_(outcome.run_dir / "faults.txt", std::ios::app),
        tensorboard_(config, outcome.run_dir) {
    json_.preserve_proto_field_names = true;
    for (const msg::EvalResult& row : outcome_.curve) seen_results_.insert(Key(row));
  }

  void Run(RoleHost& host) {
    host_ = &host;
    started_ = Clock::now();
    RunProgress progress;
    progress.run_id = config_.run_id();
    progress.total_steps = config_.total_steps();
    if (!outcome_.curve.empty()) progress.last_eval = outcome_.curve.back();
    auto report = [&] {
      progress.elapsed_s = Seconds(Clock::now() - started_);
      progress.env_steps = actor_steps_.total();
      if (progress.last_eval && progress.last_eval->final())
        progress.env_steps = config_.total_steps();
      progress.steps_per_s = progress.elapsed_s > 0 ? progress.env_steps / progress.elapsed_s : 0;
      if (options_.on_progress) options_.on_progress(progress);
    };
    try {
      host.Start();
      // A role that hangs before its first stats is as silent as one that hangs later.
      for (const RoleName& role : RunRoles(config_.actor().num_actors()))
        last_stats_[role.str()] = Clock::now();
      auto last_report = Clock::now();
      while (!final_seen_) {
        if (options_.interrupt && options_.interrupt->load()) Suspend("interrupted");
        if (auto result = results_.Take(std::chrono::milliseconds(100))) {
          if (seen_results_.insert(Key(result->message)).second) {
            outcome_.curve.push_back(result->message);
            tensorboard_.Record(result->message);
            progress.last_eval = result->message;
            if (result->message.final()) final_result_at_ = Clock::now();
            report();
            last_report = Clock::now();
          }
        }
        while (auto episode = episodes_.Poll()) {
          actor_steps_.Note(episode->message);
          tensorboard_.Record(episode->message);
        }
        TakeControl();
        DrainStats();
        if (final_result_at_) final_seen_ = CurveComplete();
        if (final_seen_) break;
        for (RoleExit& exit : host.Reap()) HandleExit(std::move(exit));
        JudgeCleanExits();
        CheckHeartbeats();
        if (cut_ && host.Running() == 0) break;
        if (suspending_ && Clock::now() > suspend_deadline_) {
          spdlog::warn("launcher: the run did not reach a cut within {} s; stopping it",
                       kSuspendTimeout.count());
          break;
        }
        if (!suspending_ && !cut_ && host.Running() == 0 && pending_clean_.empty())
          throw std::runtime_error("every role ended without the final evaluation; see " +
                                   (outcome_.run_dir / "logs").string());
        if (Clock::now() - last_report > std::chrono::seconds(1)) {
          report();
          last_report = Clock::now();
        }
      }
      outcome_.completed = final_seen_;
      outcome_.suspended = !final_seen_ && cut_.has_value();
      outcome_.cut_update = cut_.value_or(0);
      StopRoles(final_seen_ ? "run complete" : "suspended");
      DrainStats();
    } catch (...) {
      StopRoles("a role failed");
      throw;
    }
  }

 private:
  // The scheduled evaluation steps (RunProtocol::EvaluationSteps) that have no result yet.
  std::vector<uint64_t> MissingEvaluations() const {
    std::vector<uint64_t> missing;
    for (uint64_t step : RunProtocol(config_).EvaluationSteps())
      if (!seen_results_.count({step, false})) missing.push_back(step);
    return missing;
  }

  // After the final result: whether the curve is complete. An evaluation the evaluator
  // missed while it was being restarted comes again (the learner republishes unacknowledged
  // snapshots every few seconds); one that has not come within kMissingEvaluationsWait is
  // recorded as a fault and the run completes without it.
  bool CurveComplete() {
    const std::vector<uint64_t> missing = MissingEvaluations();
    if (missing.empty()) return true;
    if (Clock::now() - *final_result_at_ < kMissingEvaluationsWait) return false;
    std::string steps;
    for (uint64_t step : missing) steps += (steps.empty() ? "" : ", ") + std::to_string(step);
    Record("evaluator", "no evaluation of steps " + steps, "run completed without them");
    return true;
  }

  static std::pair<uint64_t, bool> Key(const msg::EvalResult& result) {
    return {result.env_step(), result.final()};
  }

  void Publish(msg::Control::Command command, const std::string& reason) {
    msg::Control message;
    message.set_command(command);
    message.set_reason(reason);
    try {
      control_.Publish(message);
    } catch (const std::exception& error) {
      spdlog::warn("launcher: could not publish {}: {}", msg::Control::Command_Name(command),
                   error.what());
    }
  }

  void Suspend(const std::string& why) {
    if (suspending_) return;
    suspending_ = true;
    suspend_deadline_ = Clock::now() + kSuspendTimeout;
    spdlog::info("launcher: {}; asking the learner to cut the run", why);
    Publish(msg::Control::COMMAND_SUSPEND, why);
  }

  void TakeControl() {
    while (auto control = control_in_.Poll()) {
      // A role that took another for lost stops the run (replay/replay_service.h,
      // learner/learner_service.h): its reason is the run's error.
      if (control->message.command() == msg::Control::COMMAND_STOP &&
          control->sender != "launcher") {
        Record(control->sender, "stopped the run: " + control->message.reason(), "run stopped");
        throw std::runtime_error(control->message.reason() +
                                 "; continue the run with `unthrottle run --resume " +
                                 outcome_.run_dir.string() + "`");
      }
      if (control->message.command() != msg::Control::COMMAND_CUT) continue;
      cut_ = control->message.update();
      suspending_ = true;
      if (suspend_deadline_ == Clock::time_point{})
        suspend_deadline_ = Clock::now() + kSuspendTimeout;
      spdlog::info("launcher: the learner cut the run after update {}", *cut_);
    }
  }

  void DrainStats() {
    while (auto received = stats_.Poll()) {
      std::string body;
      google::protobuf::util::MessageToJsonString(received->message, &body, json_);
      stats_log_ << "{\"sender\":" << JsonQuoted(received->sender) << ",\"stats\":" << body
                 << "}\n";
      stats_log_.flush();
      tensorboard_.Record(received->sender, received->message);
      actor_steps_.Note(received->sender, received->message);
      last_stats_[received->sender] = Clock::now();
      outcome_.final_stats[received->sender] = std::move(received->message);
    }
    tensorboard_.Flush();
  }

  void Record(const std::string& role, const std::string& what, const std::string& action) {
    FaultEvent fault{Seconds(Clock::now() - started_), role, what, action};
    spdlog::warn("launcher: {}", FormatFault(fault));
    faults_log_ << FormatFault(fault) << "\n";
    faults_log_.flush();
    outcome_.faults.push_back(std::move(fault));
  }

  // Restarts `exit.role` or gives the run up.
  void Recover(const RoleExit& exit, const std::string& what) {
    int& restarts = restarts_[exit.role];
    const std::string resume_hint =
        "; continue the run with `unthrottle run --resume " + outcome_.run_dir.string() + "`";
    if (!host_->CanRestart()) {
      Record(exit.role, what, "run stopped");
      throw std::runtime_error(exit.role + " " + what + resume_hint);
    }
    if (restarts >= options_.max_restarts) {
      Record(exit.role, what,
             "run stopped: restarted " + std::to_string(restarts) + " times already");
      throw std::runtime_error(exit.role + " " + what + " (restarted " + std::to_string(restarts) +
                               " times already); see " + exit.log.string() + resume_hint);
    }
    ++restarts;
    if (IsActorName(exit.role)) ++outcome_.actor_restarts;
    Record(exit.role, what + " (log " + exit.log.string() + ")",
           RestartAction(exit.role, outcome_.run_dir));
    host_->Restart(exit.role);
    last_stats_[exit.role] = Clock::now();
  }

  void HandleExit(RoleExit exit) {
    last_stats_.erase(exit.role);
    if (cut_) return;  // every role ends after the cut
    if (!exit.clean) {
      if (suspending_) {
        Record(exit.role, exit.how, "not restarted: the run is being suspended");
        return;
      }
      Recover(exit, exit.how);
      return;
    }
    // An actor ends by itself once its budget is used; the others only after the final
    // evaluation, a cut or a STOP; a signal from outside makes them end cleanly too.
    if (ActorFinished(exit.role)) return;
    pending_clean_.push_back({std::move(exit), Clock::now()});
  }

  // An actor whose last stats say its budget is used ("finished").
  bool ActorFinished(const std::string& role) const {
    if (!IsActorName(role)) return false;
    const auto found = outcome_.final_stats.find(role);
    if (found == outcome_.final_stats.end()) return false;
    const auto value = found->second.values().find(stats::kFinished);
    return value != found->second.values().end() && value->second == 1.0;
  }

  void JudgeCleanExits() {
    while (!pending_clean_.empty()) {
      auto& [exit, when] = pending_clean_.front();
      if (final_seen_ || cut_ || suspending_) {
        pending_clean_.clear();
        return;
      }
      if (ActorFinished(exit.role)) {
        pending_clean_.erase(pending_clean_.begin());
        continue;
      }
      if (Clock::now() - when < kCleanExitGrace) return;
      const RoleExit ended = exit;
      pending_clean_.erase(pending_clean_.begin());
      Recover(ended, "exited before the run was done");
    }
  }

  void CheckHeartbeats() {
    if (!host_->CanRestart() || suspending_) return;
    const auto limit = std::chrono::duration<double>(options_.heartbeat_timeout_s);
    for (auto it = last_stats_.begin(); it != last_stats_.end();) {
      if (Clock::now() - it->second < limit || !host_->IsRunning(it->first)) {
        ++it;
        continue;
      }
      std::ostringstream what;
      what << "sent no stats for " << options_.heartbeat_timeout_s << " s";
      Record(it->first, what.str(), "killed (taken for hung)");
      host_->Kill(it->first);
      it = last_stats_.erase(it);
    }
  }

  void StopRoles(const char* reason) {
    Publish(msg::Control::COMMAND_STOP, reason);
    host_->Stop(/*grace_s=*/10.0);
  }

  const LaunchOptions& options_;
  const config::RunConfig& config_;
  RunOutcome& outcome_;
  wire::Participant participant_;
  wire::Subscriber<msg::EvalResult> results_;
  wire::Subscriber<msg::EpisodeSummary> episodes_;
  wire::Subscriber<msg::Stats> stats_;
  wire::Subscriber<msg::Control> control_in_;
  wire::Publisher<msg::Control> control_;
  // Every role's stats, as they came, so that a finished run can be read back.
  std::ofstream stats_log_;
  std::ofstream faults_log_;
  // The stats, episodes and evaluations again, as TensorBoard scalars (<run_dir>/tb/).
  tb::RunRecorder tensorboard_;
  google::protobuf::util::JsonPrintOptions json_;

  RoleHost* host_ = nullptr;
  Clock::time_point started_;
  std::set<std::pair<uint64_t, bool>> seen_results_;
  // RunProgress::env_steps: from the actors' stats as well as their episode ends, so that it
  // moves within an episode.
  ActorStepTally actor_steps_;
  std::map<std::string, Clock::time_point> last_stats_;
  std::map<std::string, int> restarts_;
  std::vector<std::pair<RoleExit, Clock::time_point>> pending_clean_;
  bool final_seen_ = false;  // the final result and every scheduled one are in
  std::optional<Clock::time_point> final_result_at_;
  bool suspending_ = false;
  Clock::time_point suspend_deadline_{};
  std::optional<uint64_t> cut_;
};

}  // namespace

std::string FormatFault(const FaultEvent& fault) {
  std::ostringstream line;
  line << "+" << std::fixed << std::setprecision(1) << fault.at_s << " s " << fault.role << ": "
       << fault.what << "; " << fault.action;
  return line.str();
}

RunOutcome LaunchRun(const LaunchOptions& options) {
  RunOutcome outcome;
  config::RunConfig config;
  if (options.resume) {
    if (options.run_dir.empty()) throw ConfigError("resume: the run folder is required");
    config = options.resume_config ? *options.resume_config : LoadRunForResume(options.run_dir);
    if (config.mode() == "serial")
      throw ConfigError("mode: a serial run is not resumable (" + options.run_dir.string() +
                        "); start it again");
    outcome.run_dir = options.run_dir;
    outcome.curve = ReadCurve(options.run_dir / "curve.csv").rows;
    spdlog::info("launcher: resuming run {} in {}: {}", config.run_id(), options.run_dir.string(),
                 DescribeResumeState(config, options.run_dir));
    NoteResume(options.run_dir);
  } else {
    config = ResolveRunConfig(options.config);
    const std::string learner_threads = ResolveLearnerThreads(config, options.parallel_runs);
    outcome.run_dir = options.run_dir.empty()
                          ? std::filesystem::path(config.output_dir()) / config.run_id()
                          : options.run_dir;
    PrepareRunFolder(config, outcome.run_dir, learner_threads);
  }
  outcome.run_id = config.run_id();
  if (config.mode() == "serial")
    return SerialRun(config, outcome.run_dir).Run(options.on_progress, options.interrupt);

  const auto started = Clock::now();
  Launch launch(options, config, outcome);
  const HostSetup setup{config, outcome.run_dir,
                        options.bin_dir.empty() ? ThisBinaryDir() : options.bin_dir,
                        options.resume};
  std::unique_ptr<RoleHost> host =
      config.mode() == "process" ? MakeProcessHost(setup) : MakeEmbeddedHost(setup);
  launch.Run(*host);
  outcome.wall_s = Seconds(Clock::now() - started);
  if (outcome.completed || outcome.suspended)
    NoteLaunchEnd(outcome.run_dir, outcome.wall_s, outcome.completed ? "completed" : "suspended");
  return outcome;
}

}  // namespace unthrottle::deploy
