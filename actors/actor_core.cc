#include "actors/actor_core.h"

#include <algorithm>
#include <utility>

namespace unthrottle::actors {

ActorCore::ActorCore(const config::RunConfig& config, uint32_t actor_id, int obs_dim, int act_dim)
    : protocol_(config),
      flush_transitions_(static_cast<uint32_t>(config.actor().flush_transitions())),
      flush_after_(std::chrono::duration_cast<Clock::duration>(
          std::chrono::duration<double, std::milli>(config.actor().flush_ms()))),
      actor_id_(actor_id),
      obs_dim_(static_cast<uint32_t>(obs_dim)),
      act_dim_(static_cast<uint32_t>(act_dim)) {}

void ActorCore::OnControl(const msg::Control& control) {
  if (control.command() == msg::Control::COMMAND_STOP) stop_requested_ = true;
  if (control.command() == msg::Control::COMMAND_CUT) cut_ = control.update();
}

ActorCore::CreditKind ActorCore::Classify(const msg::Credit& credit, uint64_t steps) const {
  if (!credit_) return CreditKind::kFirst;
  if (credit.replay_instance() != credit_->replay_instance()) return CreditKind::kRestartedReplay;
  // One replay's credit never shrinks but there; the actor never stepped past what it had.
  if (credit.max_actor_steps() < credit_->max_actor_steps() && credit.max_actor_steps() < steps)
    return CreditKind::kTakenBack;
  return CreditKind::kSame;
}

void ActorCore::AcceptCredit(const msg::Credit& credit, Clock::time_point now) {
  if (!credit_ || credit.actor_inserted() != credit_->actor_inserted() ||
      credit.actor_collected() != credit_->actor_collected())
    inserted_changed_ = now;
  if (credit_ && credit.replay_instance() != credit_->replay_instance())
    unconfirmed_restart_ = true;
  credit_ = credit;
  credit_at_ = now;
  if (!ReplayLacks()) unconfirmed_restart_ = false;
  log_.Acknowledge(credit.actor_inserted(), credit.actor_persisted());
}

std::optional<ActorCore::Clock::duration> ActorCore::CreditSilence(Clock::time_point now) const {
  if (!credit_) return std::nullopt;
  return now - credit_at_;
}

ActorCore::Next ActorCore::Decide(uint64_t steps, uint64_t policy_version, bool host_stop,
                                  bool save_on_stop) const {
  if (cut_ || (host_stop && save_on_stop)) return Next::kSuspend;
  if (host_stop || stop_requested_) return Next::kStop;
  if (credit_ && credit_->budget_exhausted() && steps >= credit_->max_actor_steps())
    return Next::kFinish;
  if (!credit_ || steps >= credit_->max_actor_steps()) return Next::kWaitForCredit;
  if (static_cast<int64_t>(policy_version) < protocol_.RequiredVersion(EstimatedGlobalReported()))
    return Next::kWaitForWeights;
  return Next::kStep;
}

ActorCore::StepPlan ActorCore::PlanStep(uint64_t steps, int num_envs) const {
  StepPlan plan;
  const uint64_t credit_left = credit_->max_actor_steps() - steps;
  plan.count = static_cast<int>(std::min<uint64_t>(static_cast<uint64_t>(num_envs), credit_left));
  const int64_t warm_up_left = protocol_.learning_starts() - EstimatedGlobalCollected(steps);
  plan.uniform = static_cast<int>(std::clamp<int64_t>(warm_up_left, 0, plan.count));
  return plan;
}

bool ActorCore::FlushDue(uint64_t steps_before, uint32_t pending, Clock::time_point now) {
  if (reported_ == steps_before) unreported_since_ = now;
  return pending >= flush_transitions_ || now - unreported_since_ >= flush_after_;
}

std::optional<msg::TransitionBatch> ActorCore::Seal(msg::TransitionBatch pending, uint64_t steps) {
  if (pending.count() == 0 && reported_ == steps) return std::nullopt;
  pending.set_actor_id(actor_id_);
  pending.set_obs_dim(obs_dim_);
  pending.set_act_dim(act_dim_);
  pending.set_actor_steps(steps);
  pending.set_sent_before(sent_);
  reported_ = steps;
  if (pending.count() > 0) {
    sent_ += pending.count();
    log_.Add(pending, sent_);
  }
  return pending;
}

msg::TransitionBatch ActorCore::Report() const {
  msg::TransitionBatch report;
  report.set_actor_id(actor_id_);
  report.set_obs_dim(obs_dim_);
  report.set_act_dim(act_dim_);
  report.set_actor_steps(reported_);
  report.set_sent_before(sent_);
  return report;
}

std::optional<ActorCore::Resend> ActorCore::ResendIfStuck(Clock::time_point now) {
  if (!credit_ || !ReplayLacks()) return std::nullopt;
  if (now - inserted_changed_ < kResendAfter || now - last_resend_ < kResendAfter)
    return std::nullopt;
  return ResendAt(now);
}

std::optional<ActorCore::Resend> ActorCore::ResendToNewReader(Clock::time_point now,
                                                              int replay_readers) {
  const bool grew = replay_readers_ && replay_readers > *replay_readers_;
  replay_readers_ = replay_readers;
  if (!grew || !unconfirmed_restart_ || !credit_ || !ReplayLacks()) return std::nullopt;
  unconfirmed_restart_ = false;
  return ResendAt(now);
}

bool ActorCore::ReplayLacks() const {
  return credit_->actor_inserted() < sent_ || credit_->actor_collected() < reported_;
}

ActorCore::Resend ActorCore::ResendAt(Clock::time_point now) {
  last_resend_ = now;
  Resend resend;
  const uint64_t have = credit_->actor_inserted();
  if (have < sent_) {
    if (std::optional<std::vector<msg::TransitionBatch>> missing = log_.After(have))
      resend.batches = std::move(*missing);
  }
  resend.report = Report();
  return resend;
}

void ActorCore::StartOverAt(uint64_t have) {
  sent_ = have;
  reported_ = have;
  log_.Reset(have);
  ++started_over_;
}

void ActorCore::Adopt(uint64_t sent, uint64_t steps, ResendLog log) {
  sent_ = sent;
  reported_ = steps;
  log_ = std::move(log);
}

void ActorCore::CountResent(const std::vector<msg::TransitionBatch>& batches) {
  for (const msg::TransitionBatch& batch : batches) resent_ += batch.count();
}

int64_t ActorCore::EstimatedGlobalReported() const {
  return static_cast<int64_t>(credit_->collected_total()) + static_cast<int64_t>(reported_) -
         static_cast<int64_t>(credit_->actor_collected());
}

int64_t ActorCore::EstimatedGlobalCollected(uint64_t steps) const {
  return static_cast<int64_t>(credit_->collected_total()) + static_cast<int64_t>(steps) -
         static_cast<int64_t>(credit_->actor_collected());
}

std::optional<int64_t> ActorCore::PolicyLag(uint64_t policy_version) const {
  if (!credit_) return std::nullopt;
  return std::max<int64_t>(
      0, protocol_.UpdatesDue(EstimatedGlobalReported()) - static_cast<int64_t>(policy_version));
}

std::optional<std::string> HeldBackProblem(const config::RunConfig& config, const EnvSpec& spec) {
  const config::ActorConfig& actor = config.actor();
  const int64_t held_back =
      static_cast<int64_t>(actor.blame_history()) * actor.envs_per_actor() * actor.num_actors();
  const RunProtocol protocol(config);
  if (!spec.has_failures || protocol.total_updates() == 0 ||
      held_back <= protocol.learning_starts())
    return std::nullopt;
  return "replay.learning_starts " + std::to_string(protocol.learning_starts()) + " is below the " +
         std::to_string(held_back) + " transitions that " + spec.name +
         "'s blame windows may hold back (actor.blame_history x envs_per_actor x num_actors): "
         "the first update would find nothing to sample";
}

}  // namespace unthrottle::actors
