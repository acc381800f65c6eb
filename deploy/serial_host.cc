#include "deploy/serial_host.h"

#include <google/protobuf/util/json_util.h>
#include <spdlog/spdlog.h>

#include <stdexcept>
#include <utility>

#include "common/json_text.h"
#include "common/role_name.h"
#include "common/run_config.h"
#include "common/seconds.h"
#include "learner/blas_info.h"
#include "learner/checkpoint_file.h"
#include "learner/run_backend.h"
#include "proto/unthrottle/stats_keys.h"

namespace unthrottle::deploy {
namespace {

constexpr auto kStatsInterval = std::chrono::seconds(1);
constexpr uint32_t kActor = 0;

const config::RunConfig& RequireSerial(const config::RunConfig& config) {
  if (config.mode() != "serial")
    throw ConfigError("mode: SerialRun runs mode \"serial\" (got \"" + config.mode() + "\")");
  return config;
}

}  // namespace

SerialRun::SerialRun(const config::RunConfig& config, std::filesystem::path run_dir)
    : config_(RequireSerial(config)),
      run_dir_(std::move(run_dir)),
      flush_transitions_(static_cast<uint32_t>(config.actor().flush_transitions())),
      started_(Clock::now()),
      collector_(config, kActor),
      actor_(config, kActor, collector_.spec().obs_dim, collector_.spec().act_dim),
      replay_(config),
      learner_(config, /*repeat_requests=*/false),
      trainer_(learner::MakeRunBackend(config), config.sac().batch_size()),
      checkpoints_(run_dir_),
      curve_(run_dir_ / "curve.csv"),
      stats_log_(run_dir_ / "stats.jsonl", std::ios::app),
      tensorboard_(config, run_dir_),
      last_stats_(started_),
      last_report_(started_) {
  if (std::optional<std::string> problem = actors::HeldBackProblem(config, collector_.spec()))
    throw std::invalid_argument(*problem);
  // LibTorch's OpenBLAS started its idle pool when it loaded: one thread means none of it.
  learner::SetBlasThreads(1);
  learner::StopBlasThreads();
  outcome_.run_id = config.run_id();
  outcome_.run_dir = run_dir_;
}

RunOutcome SerialRun::Run(const std::function<void(const RunProgress&)>& on_progress,
                          const std::atomic<bool>* interrupt) {
  on_progress_ = on_progress;
  spdlog::info("serial: {} steps of '{}', {} updates, one thread", config_.total_steps(),
               collector_.spec().name, learner_.total_updates());
  // The learner's start: weights version 0 (the actor's first policy), its evaluations (step
  // 0, and those up to learning_starts), the first requests; then the replay's first credit.
  learner_.Start(Clock::now());
  policy_.emplace(trainer_.Weights(learner_.done()));
  for (uint64_t step : learner_.InitialEvaluations()) Evaluate(step, /*final=*/false);
  for (const msg::SampleRequest& request : learner_.OpenWindow(Clock::now())) Request(request);
  actor_.AcceptCredit(replay_.CreditFor(kActor), Clock::now());

  bool collecting = true;
  while (collecting) {
    if (interrupt && interrupt->load()) break;
    RecordStats(/*force=*/false);
    Report(/*force=*/false);
    switch (actor_.Decide(collector_.steps(), policy_->version(), /*host_stop=*/false,
                          /*save_on_stop=*/false)) {
      case actors::ActorCore::Next::kStep:
        Step();
        break;
      case actors::ActorCore::Next::kWaitForCredit:
      case actors::ActorCore::Next::kWaitForWeights:
        Flush();
        if (!Advance()) throw std::logic_error(Stalled());
        break;
      case actors::ActorCore::Next::kFinish:
        collector_.ReleaseHeld(pending_);
        Flush();
        collecting = false;
        break;
      case actors::ActorCore::Next::kStop:
      case actors::ActorCore::Next::kSuspend:
        throw std::logic_error("serial: the actor was stopped, but nothing here stops it");
    }
  }
  while (!collecting && !learner_.finished()) {
    if (interrupt && interrupt->load()) break;
    if (!Advance()) throw std::logic_error(Stalled());
  }
  if (learner_.finished() && !collecting) {
    Evaluate(static_cast<uint64_t>(config_.total_steps()), /*final=*/true);
    outcome_.completed = true;
  } else {
    spdlog::info("serial: interrupted after {} steps and {} updates", collector_.steps(),
                 learner_.done());
  }
  checkpoints_.Write(trainer_.backend(), learner_, config_);
  RecordStats(/*force=*/true);
  Report(/*force=*/true);
  outcome_.wall_s = Seconds(Clock::now() - started_);
  spdlog::info("serial: {} after {} steps, {} updates in {:.1f} s",
               outcome_.completed ? "done" : "stopped", collector_.steps(), learner_.done(),
               outcome_.wall_s);
  return std::move(outcome_);
}

void SerialRun::Step() {
  const actors::ActorCore::StepPlan plan =
      actor_.PlanStep(collector_.steps(), collector_.num_envs());
  collector_.Step(*policy_, plan.count, plan.uniform, pending_, ended_);
  if (!ended_.empty()) {
    Flush();
    for (const msg::EpisodeSummary& summary : ended_) tensorboard_.Record(summary);
    episodes_ += ended_.size();
  } else if (pending_.count() >= flush_transitions_) {
    Flush();
  }
}

void SerialRun::Flush() {
  std::optional<msg::TransitionBatch> batch = actor_.Seal(std::move(pending_), collector_.steps());
  pending_.Clear();
  if (!batch) return;
  const replay::AdmitResult admitted = replay_.Admit(*batch);
  if (admitted.admission != replay::Admission::kInserted)
    throw std::logic_error("serial: the replay refused the actor's batch after step " +
                           std::to_string(collector_.steps()) + ": " + admitted.reason);
}

bool SerialRun::Advance() {
  bool served = false;
  while (replay_.ServeNext(&served_)) {
    served = true;
    const uint64_t index = served_.request_index();
    if (!learner_.Receive(std::move(served_), Clock::now()))
      throw std::logic_error("serial: the learner refused the batch for index " +
                             std::to_string(index));
    served_.Clear();
    while (std::optional<msg::SampleBatch> batch = learner_.TakeNext()) Apply(*batch);
  }
  actor_.AcceptCredit(replay_.CreditFor(kActor), Clock::now());
  return served;
}

void SerialRun::Apply(const msg::SampleBatch& batch) {
  trainer_.TrainOrReject(batch, learner_);
  const learner::LearnerCore::AfterIndex after =
      learner_.FinishIndex(batch.env_steps(), Clock::now());
  if (after.request) Request(*after.request);
  for (uint64_t step : after.evaluations) Evaluate(step, /*final=*/false);
  if (after.checkpoint) checkpoints_.Write(trainer_.backend(), learner_, config_);
  if (after.weights) policy_->Load(trainer_.Weights(learner_.done()));
}

void SerialRun::Request(const msg::SampleRequest& request) {
  if (std::optional<std::string> problem = replay_.AddRequest(request))
    throw std::logic_error("serial: the replay refused a request: " + *problem);
}

void SerialRun::Evaluate(uint64_t env_step, bool final) {
  msg::EvalResult result =
      EvaluateSnapshot(config_.env(), trainer_.Snapshot(env_step, final, learner_.done()));
  curve_.Append(result);
  tensorboard_.Record(result);
  tensorboard_.Flush();
  outcome_.curve.push_back(std::move(result));
  Report(/*force=*/true);
}

void SerialRun::RecordStats(bool force) {
  const Clock::time_point now = Clock::now();
  if (!force && now - last_stats_ < kStatsInterval) return;
  const double interval = Seconds(now - last_stats_);
  const double wall = Seconds(now - started_);
  auto rate = [interval](uint64_t now_count, uint64_t then_count) {
    return interval > 0 ? static_cast<double>(now_count - then_count) / interval : 0.0;
  };
  std::vector<msg::Stats> all(3);

  msg::Stats& replay = all[0];
  replay.set_role(RoleName::Replay().str());
  const replay::RateLimiter& limiter = replay_.limiter();
  auto& r = *replay.mutable_values();
  r[stats::kSize] = static_cast<double>(replay_.table().size());
  r[stats::kCapacity] = static_cast<double>(replay_.table().capacity());
  r[stats::kInsertedTotal] = static_cast<double>(limiter.inserted_total());
  r[stats::kCollectedTotal] = static_cast<double>(limiter.collected_total());
  r[stats::kServed] = static_cast<double>(limiter.served());
  r["pending_requests"] = static_cast<double>(replay_.pending_requests());
  r[stats::kMeasuredRatio] = limiter.MeasuredRatio();
  r[stats::kLead] = limiter.Lead();
  r["accepted_batches"] = static_cast<double>(replay_.counters().accepted_batches);
  r[stats::kRejectedBatches] = static_cast<double>(replay_.counters().rejected_batches);

  msg::Stats& learner = all[1];
  learner.set_role(RoleName::Learner().str());
  trainer_.AddStats(learner_, checkpoints_, policy_ ? policy_->version() : 0, interval, learner);

  msg::Stats& actor = all[2];
  actor.set_role(RoleName::Actor(kActor).str());
  auto& a = *actor.mutable_values();
  a[stats::kStepsPerS] = rate(collector_.steps(), steps_at_last_stats_);
  a[stats::kActorSteps] = static_cast<double>(collector_.steps());
  a["sent"] = static_cast<double>(actor_.sent());
  a["reported"] = static_cast<double>(actor_.reported());
  a["held_back"] = static_cast<double>(collector_.held());
  a[stats::kEpisodes] = static_cast<double>(episodes_);
  if (policy_) {
    a[stats::kPolicyVersion] = static_cast<double>(policy_->version());
    if (std::optional<int64_t> lag = actor_.PolicyLag(policy_->version()))
      a[stats::kPolicyLag] = static_cast<double>(*lag);
  }
  a[stats::kFinished] = outcome_.completed ? 1.0 : 0.0;

  google::protobuf::util::JsonPrintOptions json;
  json.preserve_proto_field_names = true;
  for (msg::Stats& stats : all) {
    stats.set_wall_time_s(wall);
    std::string body;
    google::protobuf::util::MessageToJsonString(stats, &body, json);
    stats_log_ << "{\"sender\":" << JsonQuoted(stats.role()) << ",\"stats\":" << body << "}\n";
    tensorboard_.Record(stats.role(), stats);
    outcome_.final_stats[stats.role()] = std::move(stats);
  }
  stats_log_.flush();
  tensorboard_.Flush();
  last_stats_ = now;
  steps_at_last_stats_ = collector_.steps();
}

void SerialRun::Report(bool force) {
  if (!on_progress_) return;
  const Clock::time_point now = Clock::now();
  if (!force && now - last_report_ < kStatsInterval) return;
  last_report_ = now;
  RunProgress progress;
  progress.run_id = config_.run_id();
  progress.env_steps = collector_.steps();
  progress.total_steps = static_cast<uint64_t>(config_.total_steps());
  progress.elapsed_s = Seconds(now - started_);
  progress.steps_per_s = progress.elapsed_s > 0 ? progress.env_steps / progress.elapsed_s : 0;
  if (!outcome_.curve.empty()) progress.last_eval = outcome_.curve.back();
  on_progress_(progress);
}

std::string SerialRun::Stalled() const {
  const std::optional<msg::Credit>& credit = actor_.credit();
  return "serial: stalled after " + std::to_string(collector_.steps()) + " steps (credit " +
         std::to_string(credit ? credit->max_actor_steps() : 0) + ", policy version " +
         std::to_string(policy_ ? policy_->version() : 0) + ") and " +
         std::to_string(learner_.done()) +
         " updates (replay: " + std::to_string(replay_.limiter().collected_total()) +
         " steps collected, " + std::to_string(replay_.table().size()) + " rows, " +
         std::to_string(replay_.pending_requests()) +
         " requests pending): nothing the replay or the learner can do lets the actor go on";
}

}  // namespace unthrottle::deploy
