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
#include "proto/wire/raw_endpoint.h"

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
      started_(Clock::now()),
      actor_(config, kActor, started_, actors::Actor::FlushClock::kOff),
      replay_(config),
      learner_(config, /*repeat_requests=*/false),
      trainer_(learner::MakeRunBackend(config), config.sac().batch_size()),
      checkpoints_(run_dir_),
      curve_(run_dir_ / "curve.csv"),
      stats_log_(run_dir_ / "stats.jsonl", std::ios::app),
      tensorboard_(config, run_dir_),
      last_stats_(started_),
      last_report_(started_) {
  learner_stats_.Start(started_);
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
               actor_.collector().spec().name, learner_.total_updates());
  // The learner's start: weights version 0 (the actor's first policy), its evaluations (step
  // 0, and those up to learning_starts), the first requests; then the replay's first credit.
  learner_.Start(Clock::now());
  SendWeights();
  for (uint64_t step : learner_.InitialEvaluations()) Evaluate(step, /*final=*/false);
  for (const msg::SampleRequest& request : learner_.OpenWindow(Clock::now())) Request(request);
  SendCredit();

  bool collecting = true;
  while (collecting) {
    if (interrupt && interrupt->load()) break;
    RecordStats(/*force=*/false);
    Report(/*force=*/false);
    switch (actor_.Decide(/*host_stop=*/false, /*save_on_stop=*/false)) {
      case actors::ActorCore::Next::kStep:
        Store(actor_.Step(Clock::now()));
        break;
      case actors::ActorCore::Next::kWaitForCredit:
        Store(actor_.BeginWait(actors::WaitTally::Wait::kCredit, Clock::now()));
        if (!Advance()) throw std::logic_error(Stalled());
        break;
      case actors::ActorCore::Next::kWaitForWeights:
        Store(actor_.BeginWait(actors::WaitTally::Wait::kWeights, Clock::now()));
        if (!Advance()) throw std::logic_error(Stalled());
        break;
      case actors::ActorCore::Next::kFinish:
        Store(actor_.Finish(Clock::now()));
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
    spdlog::info("serial: interrupted after {} steps and {} updates", actor_.steps(),
                 learner_.done());
  }
  checkpoints_.Write(trainer_.backend(), learner_, config_);
  RecordStats(/*force=*/true);
  Report(/*force=*/true);
  outcome_.wall_s = Seconds(Clock::now() - started_);
  spdlog::info("serial: {} after {} steps, {} updates in {:.1f} s",
               outcome_.completed ? "done" : "stopped", actor_.steps(), learner_.done(),
               outcome_.wall_s);
  return std::move(outcome_);
}

void SerialRun::Store(const actors::Actor::Out& out) {
  if (!out.resent.empty())
    throw std::logic_error("serial: the actor sent " + std::to_string(out.resent.size()) +
                           " batches again after step " + std::to_string(actor_.steps()) +
                           ", but nothing here loses one");
  for (const msg::TransitionBatch& batch : out.transitions) {
    const replay::AdmitResult admitted = replay_.Admit(batch);
    if (admitted.admission != replay::Admission::kInserted)
      throw std::logic_error("serial: the replay refused the actor's batch after step " +
                             std::to_string(actor_.steps()) + ": " + admitted.reason);
  }
  for (const msg::EpisodeSummary& summary : out.episodes) tensorboard_.Record(summary);
}

void SerialRun::SendCredit() { Store(actor_.OnCredit(replay_.CreditFor(kActor), Clock::now())); }

void SerialRun::SendWeights() {
  const msg::PolicyWeights& weights = trainer_.Weights(learner_.done());
  const uint64_t rejected = actor_.weights_rejected();
  actor_.OnWeights(weights, RoleName::Learner().str());
  if (actor_.weights_rejected() != rejected)
    throw std::logic_error("serial: the actor rejected the learner's weights of version " +
                           std::to_string(weights.version()));
  learner_stats_.WeightsPublished(weights.version());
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
  SendCredit();
  return served;
}

void SerialRun::Apply(const msg::SampleBatch& batch) {
  trainer_.TrainOrReject(batch, learner_);
  const learner::LearnerCore::AfterIndex after =
      learner_.FinishIndex(batch.env_steps(), Clock::now());
  if (after.request) Request(*after.request);
  for (uint64_t step : after.evaluations) Evaluate(step, /*final=*/false);
  if (after.checkpoint) checkpoints_.Write(trainer_.backend(), learner_, config_);
  if (after.weights) SendWeights();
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
  std::vector<msg::Stats> all(3);

  msg::Stats& replay = all[0];
  replay.set_role(RoleName::Replay().str());
  replay.set_wall_time_s(Seconds(now - started_));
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

  // The learner and the actor as their roles make them, without the wire: no receive counts.
  all[1] = learner_stats_.Take(now, trainer_, learner_, checkpoints_, /*batches=*/{});
  all[2] = actor_.TakeStats(now, /*credit_received=*/{}, /*weights_received=*/{});

  google::protobuf::util::JsonPrintOptions json;
  json.preserve_proto_field_names = true;
  for (msg::Stats& stats : all) {
    std::string body;
    google::protobuf::util::MessageToJsonString(stats, &body, json);
    stats_log_ << "{\"sender\":" << JsonQuoted(stats.role()) << ",\"stats\":" << body << "}\n";
    tensorboard_.Record(stats.role(), stats);
    outcome_.final_stats[stats.role()] = std::move(stats);
  }
  stats_log_.flush();
  tensorboard_.Flush();
  last_stats_ = now;
}

void SerialRun::Report(bool force) {
  if (!on_progress_) return;
  const Clock::time_point now = Clock::now();
  if (!force && now - last_report_ < kStatsInterval) return;
  last_report_ = now;
  RunProgress progress;
  progress.run_id = config_.run_id();
  progress.env_steps = actor_.steps();
  progress.total_steps = static_cast<uint64_t>(config_.total_steps());
  progress.elapsed_s = Seconds(now - started_);
  progress.steps_per_s = progress.elapsed_s > 0 ? progress.env_steps / progress.elapsed_s : 0;
  if (!outcome_.curve.empty()) progress.last_eval = outcome_.curve.back();
  on_progress_(progress);
}

std::string SerialRun::Stalled() const {
  const std::optional<msg::Credit>& credit = actor_.core().credit();
  return "serial: stalled after " + std::to_string(actor_.steps()) + " steps (credit " +
         std::to_string(credit ? credit->max_actor_steps() : 0) + ", policy version " +
         std::to_string(actor_.has_policy() ? actor_.policy_version() : 0) + ") and " +
         std::to_string(learner_.done()) +
         " updates (replay: " + std::to_string(replay_.limiter().collected_total()) +
         " steps collected, " + std::to_string(replay_.table().size()) + " rows, " +
         std::to_string(replay_.pending_requests()) +
         " requests pending): nothing the replay or the learner can do lets the actor go on";
}

}  // namespace unthrottle::deploy
