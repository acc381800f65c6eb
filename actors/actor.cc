#include "actors/actor.h"

#include <spdlog/spdlog.h>

#include <stdexcept>
#include <utility>

#include "actors/actor_state_file.h"
#include "actors/saved_state.h"
#include "common/role_name.h"
#include "common/seconds.h"
#include "proto/unthrottle/stats_keys.h"

namespace unthrottle::actors {

Actor::Actor(const config::RunConfig& config, uint32_t actor_id, Clock::time_point now,
             FlushClock flush_clock)
    : config_(config),
      actor_id_(actor_id),
      name_(RoleName::Actor(actor_id).str()),
      flush_clock_(flush_clock),
      collector_(config, actor_id),
      core_(config, actor_id, collector_.spec().obs_dim, collector_.spec().act_dim),
      started_(now),
      last_stats_(now),
      resend_tally_(name_, now) {
  if (actor_id >= static_cast<uint32_t>(config.actor().num_actors())) {
    throw std::invalid_argument(
        "actor id " + std::to_string(actor_id) +
        " is outside actor.num_actors = " + std::to_string(config.actor().num_actors()));
  }
  if (std::optional<std::string> problem = HeldBackProblem(config, collector_.spec()))
    throw std::invalid_argument(*problem);
  blamed_.assign(collector_.spec().act_dim, 0);
}

void Actor::Restore(state::ActorState saved, const std::string& from) {
  if (const std::optional<std::string> misfit = SavedStateMisfit(
          saved, config_.run_id(), actor_id_, collector_.spec(), collector_.num_envs())) {
    spdlog::error("{}: ignoring the saved state {}: it is of {}", name_, from, *misfit);
    return;
  }
  if (saved.has_policy()) {
    try {
      policy_.emplace(saved.policy());
      policy_weights_ = saved.policy();
    } catch (const std::invalid_argument& error) {
      spdlog::error("{}: the saved policy does not load: {}", name_, error.what());
    }
  }
  saved_ = std::move(saved);
}

void Actor::OnControl(const msg::Control& control) {
  if (control.command() == msg::Control::COMMAND_STOP)
    spdlog::info("{}: STOP received ({})", name_, control.reason());
  else if (control.command() == msg::Control::COMMAND_CUT)
    spdlog::info("{}: the learner cut the run after update {}", name_, control.update());
  core_.OnControl(control);
}

Actor::Out Actor::OnCredit(const msg::Credit& credit, Clock::time_point now) {
  Out out;
  if (credit.actor_id() != actor_id_) return out;
  switch (core_.Classify(credit, collector_.steps())) {
    case ActorCore::CreditKind::kFirst:
      Reconcile(credit, out);
      break;
    case ActorCore::CreditKind::kRestartedReplay:
      CatchUpRestartedReplay(credit, out);
      break;
    case ActorCore::CreditKind::kTakenBack:
      spdlog::warn(
          "{}: the replay took back its credit (now {} steps, {} taken): it declared this actor "
          "lost while it was silent, and refuses the steps beyond",
          name_, credit.max_actor_steps(), collector_.steps());
      StartOverAt(credit.actor_inserted());
      break;
    case ActorCore::CreditKind::kSame:
      break;
  }
  core_.AcceptCredit(credit, now);
  return out;
}

void Actor::Reconcile(const msg::Credit& credit, Out& out) {
  const uint64_t have = credit.actor_inserted();
  if (saved_) {
    const state::ActorState saved = std::move(*saved_);
    saved_.reset();
    if (std::optional<Resumption> resumption = PlanResume(saved, have)) {
      try {
        // Nothing is pending before the first credit; the held transitions of episodes that
        // do not continue go out with the next batch.
        const int fresh = collector_.RestoreState(CollectorStateFromProto(saved), pending_);
        core_.Adopt(saved.sent(), collector_.steps(), std::move(resumption->log));
        episodes_ended_ = saved.episodes();
        spdlog::info(
            "{}: resumed from its saved state ({}): {} steps, {} sent, {} of them sent again, "
            "{} held in blame windows, {} environments on a fresh episode",
            name_,
            saved.cut_update() > 0 ? "cut after update " + std::to_string(saved.cut_update())
                                   : std::string("saved when stopped"),
            saved.steps(), saved.sent(), saved.sent() - have, collector_.held(), fresh);
        AddResent(std::move(resumption->missing), out);
        return;
      } catch (const std::invalid_argument& error) {
        spdlog::error("{}: the saved state does not load: {}", name_, error.what());
      }
    } else {
      spdlog::warn(
          "{}: the saved state (cut after update {}) has {} transitions sent, the replay "
          "holds {}: it does not fit",
          name_, saved.cut_update(), saved.sent(), have);
    }
  }
  if (have > 0) StartOverAt(have);
}

void Actor::CatchUpRestartedReplay(const msg::Credit& credit, Out& out) {
  const uint64_t have = credit.actor_inserted();
  const uint64_t sent = core_.sent();
  if (std::optional<std::vector<msg::TransitionBatch>> missing = core_.Missing(have)) {
    spdlog::warn("{}: the replay restarted holding {} of the {} transitions sent; sending {} again",
                 name_, have, sent, sent - have);
    AddResent(std::move(*missing), out);
    out.transitions.push_back(core_.Report());
    return;
  }
  spdlog::warn(
      "{}: the replay restarted holding {} of the {} transitions sent, more than the resend log "
      "keeps; continuing from there with fresh episodes",
      name_, have, sent);
  StartOverAt(have);
}

void Actor::StartOverAt(uint64_t have) {
  spdlog::info("{}: continuing after {} steps already in the replay", name_, have);
  if (collector_.steps() > 0) collector_ = Collector(config_, actor_id_);
  collector_.ResumeAt(have);
  pending_.Clear();
  core_.StartOverAt(have);
}

void Actor::AddResent(std::vector<msg::TransitionBatch> batches, Out& out) {
  core_.CountResent(batches);
  out.resent = std::move(batches);
}

Actor::Out Actor::OnReplayReaders(int readers, Clock::time_point now) {
  std::optional<ActorCore::Resend> resend = core_.ResendToNewReader(now, readers);
  if (!resend) return {};
  spdlog::info("{}: a new replay reader appeared; sending again what the restarted replay lacks",
               name_);
  return SendAgain(std::move(*resend), "resends (a restarted replay's reader appeared)");
}

Actor::Out Actor::ResendIfStuck(Clock::time_point now) {
  std::optional<ActorCore::Resend> resend = core_.ResendIfStuck(now);
  if (!resend) return {};
  return SendAgain(std::move(*resend), "resends (unacknowledged for " +
                                           std::to_string(ActorCore::kResendAfter.count()) + " s)");
}

Actor::Out Actor::SendAgain(ActorCore::Resend resend, const std::string& why) {
  Out out;
  if (!resend.batches.empty()) {
    const uint64_t resent_before = core_.resent();
    AddResent(std::move(resend.batches), out);
    ++resends_;
    resend_tally_.Add(why);
    resend_tally_.Add("transitions sent again", core_.resent() - resent_before);
  }
  out.transitions.push_back(std::move(resend.report));
  return out;
}

bool Actor::Stopped(bool host_stop) const {
  return host_stop || core_.stop_requested() || core_.cut().has_value();
}

ActorCore::Next Actor::Decide(bool host_stop, bool save_on_stop) const {
  return core_.Decide(collector_.steps(), policy_->version(), host_stop, save_on_stop);
}

Actor::Out Actor::BeginWait(WaitTally::Wait wait, Clock::time_point now) {
  Out out;
  if (waits_.waiting() == wait) return out;
  waits_.End(now);
  Flush(out);
  waits_.Begin(wait, now);
  return out;
}

Actor::Out Actor::Step(Clock::time_point now) {
  Out out;
  if (finished_) {
    finished_ = false;
    spdlog::info(
        "{}: more credit after the budget was used (taken back from a lost actor): stepping on "
        "from {} steps",
        name_, collector_.steps());
  }
  waits_.End(now);
  const ActorCore::StepPlan plan = core_.PlanStep(collector_.steps(), collector_.num_envs());
  const uint64_t steps_before = collector_.steps();
  collector_.Step(*policy_, plan.count, plan.uniform, pending_, ended_);
  const bool due = core_.FlushDue(steps_before, pending_.count(),
                                  flush_clock_ == FlushClock::kOn ? now : started_);
  if (!ended_.empty()) {
    Flush(out);
    out.episodes = ended_;
    episodes_ended_ += ended_.size();
  } else if (due) {
    Flush(out);
  }
  return out;
}

Actor::Out Actor::Finish(Clock::time_point now) {
  Out out;
  finished_ = true;
  waits_.End(now);
  collector_.ReleaseHeld(pending_);
  Flush(out);
  return out;
}

Actor::Out Actor::Suspend(Clock::time_point now) {
  Out out;
  waits_.End(now);
  if (!core_.credit()) return out;
  Flush(out);
  return out;
}

Actor::Out Actor::ReleaseHeld() {
  Out out;
  collector_.ReleaseHeld(pending_);
  Flush(out);
  return out;
}

std::optional<state::ActorState> Actor::SavedState() const {
  if (!core_.credit()) return std::nullopt;
  return MakeSavedState(config_.run_id(), actor_id_, collector_.spec(), core_,
                        collector_.SaveState(), episodes_ended_, policy_weights_);
}

void Actor::Flush(Out& out) {
  std::optional<msg::TransitionBatch> batch = core_.Seal(std::move(pending_), collector_.steps());
  pending_.Clear();
  if (!batch) return;
  const int act_dim = collector_.spec().act_dim;
  for (int i = 0; i < batch->blame_size(); ++i) blamed_[i % act_dim] += batch->blame(i) != 0;
  out.transitions.push_back(std::move(*batch));
}

void Actor::OnWeights(msg::PolicyWeights weights, const std::string& sender) {
  const EnvSpec& spec = collector_.spec();
  try {
    RequireSpaces(weights, spec.obs_dim, spec.act_dim, spec.name);
    if (policy_) {
      if (weights.version() < policy_->version()) {
        spdlog::warn("{}: weights went back from version {} to {} (learner restarted?)", name_,
                     policy_->version(), weights.version());
      }
      policy_->Load(weights);
    } else {
      policy_.emplace(weights);
    }
  } catch (const std::invalid_argument& error) {
    // Keeps acting with the policy it has (Load leaves it unchanged on a throw): one bad
    // message on the weights topic must not end the actor.
    ++weights_rejected_;
    spdlog::error("{}: weights version {} from {} rejected: {}", name_, weights.version(), sender,
                  error.what());
    return;
  }
  policy_weights_ = std::move(weights);
}

std::optional<std::string> Actor::ReplayLost(Clock::time_point now,
                                             Clock::duration lost_after) const {
  const std::optional<Clock::duration> silence = core_.CreditSilence(now);
  if (!silence || *silence < lost_after) return std::nullopt;
  return fmt::format(
      "{}: no credit from the replay for {:.0f} s (it republishes it every 0.2 s): the replay, "
      "or the network to its host, is taken for lost; the actor stops after {} steps ({} sent)",
      name_, Seconds(*silence), collector_.steps(), core_.sent());
}

msg::Stats Actor::TakeStats(Clock::time_point now, const wire::ReceiveStats& credit_received,
                            const wire::ReceiveStats& weights_received) {
  const double interval = Seconds(now - last_stats_);
  const uint64_t steps = collector_.steps();
  msg::Stats stats;
  stats.set_role(name_);
  stats.set_wall_time_s(Seconds(now - started_));
  auto& values = *stats.mutable_values();
  values[stats::kStepsPerS] =
      interval > 0 ? static_cast<double>(steps - steps_at_last_stats_) / interval : 0;
  values[stats::kActorSteps] = static_cast<double>(steps);
  values["sent"] = static_cast<double>(core_.sent());
  values["reported"] = static_cast<double>(core_.reported());
  values["held_back"] = static_cast<double>(collector_.held());
  for (size_t d = 0; d < blamed_.size(); ++d)
    values["blamed/" + std::to_string(d)] = static_cast<double>(blamed_[d]);
  values[stats::kEpisodes] = static_cast<double>(episodes_ended_);
  values["credit_waits"] = static_cast<double>(waits_.count(WaitTally::Wait::kCredit));
  values["credit_wait_s"] = waits_.seconds(WaitTally::Wait::kCredit, now);
  values["weights_waits"] = static_cast<double>(waits_.count(WaitTally::Wait::kWeights));
  values["weights_wait_s"] = waits_.seconds(WaitTally::Wait::kWeights, now);
  if (policy_) values[stats::kPolicyVersion] = static_cast<double>(policy_->version());
  if (const std::optional<msg::Credit>& credit = core_.credit()) {
    values["max_actor_steps"] = static_cast<double>(credit->max_actor_steps());
    values[stats::kInsertedTotal] = static_cast<double>(credit->inserted_total());
    // Updates between the policy acted with and the one the protocol would have by now.
    if (policy_)
      values[stats::kPolicyLag] = static_cast<double>(*core_.PolicyLag(policy_->version()));
  }
  values[stats::kFinished] = finished_ ? 1.0 : 0.0;
  values["resent"] = static_cast<double>(core_.resent());
  values["resends"] = static_cast<double>(resends_);
  values["started_over"] = static_cast<double>(core_.started_over());
  values["resend_log_bytes"] = static_cast<double>(core_.log().bytes());
  values["weights_rejected"] = static_cast<double>(weights_rejected_);
  values[stats::kCreditGaps] = static_cast<double>(credit_received.gaps);
  values["weights_superseded"] = static_cast<double>(weights_received.superseded);
  last_stats_ = now;
  steps_at_last_stats_ = steps;
  return stats;
}

}  // namespace unthrottle::actors
