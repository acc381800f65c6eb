#include "actors/actor_service.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <stdexcept>
#include <utility>

#include "actors/actor_state_file.h"
#include "actors/saved_state.h"
#include "common/role_name.h"
#include "common/seconds.h"
#include "proto/unthrottle/stats_keys.h"
#include "proto/wire/topics.h"

namespace unthrottle::actors {
namespace {

using std::chrono::milliseconds;

// How long one blocking take waits before the loop looks at the other inputs again.
constexpr milliseconds kPollInterval{10};
constexpr std::chrono::seconds kStatsInterval{1};
constexpr std::chrono::seconds kLogInterval{5};
// The discovery wait for the replay's reader; processes of one run start within seconds.
constexpr std::chrono::seconds kReaderTimeout{60};
// How long the last batch may take to be acknowledged before Run returns anyway.
constexpr std::chrono::seconds kAckTimeout{10};

}  // namespace

ActorService::ActorService(const RoleContext& context, uint32_t actor_id,
                           ActorServiceOptions options)
    : context_(context),
      actor_id_(actor_id),
      options_(options),
      name_(RoleName::Actor(actor_id).str()),
      collector_(context.config, actor_id),
      core_(context.config, actor_id, collector_.spec().obs_dim, collector_.spec().act_dim),
      transitions_(context.participant, wire::kTransitionsTopic),
      episodes_(context.participant, wire::kEpisodesTopic),
      stats_(context.participant, wire::kStatsTopic),
      weights_(context.participant, wire::kWeightsTopic),
      credit_(context.participant, wire::kCreditTopic),
      control_(context.participant, wire::kControlTopic),
      started_(Clock::now()),
      last_stats_(started_),
      resend_log_(name_, started_) {
  if (actor_id >= static_cast<uint32_t>(context.config.actor().num_actors())) {
    throw std::invalid_argument(
        "actor id " + std::to_string(actor_id) +
        " is outside actor.num_actors = " + std::to_string(context.config.actor().num_actors()));
  }
  if (std::optional<std::string> problem = HeldBackProblem(context.config, collector_.spec()))
    throw std::invalid_argument(*problem);
  blamed_.assign(collector_.spec().act_dim, 0);
  if (!options_.restore) return;
  const std::filesystem::path path = ActorStatePath(context.run_dir, actor_id);
  try {
    saved_ = ReadActorState(path);
  } catch (const std::runtime_error& error) {
    spdlog::error("{}: ignoring the saved state: {}", name_, error.what());
  }
  if (!saved_) {
    spdlog::info("{}: no saved state in {}; continuing from what the replay holds", name_,
                 path.string());
    return;
  }
  if (const std::optional<std::string> misfit = SavedStateMisfit(
          *saved_, context.config.run_id(), actor_id, collector_.spec(), collector_.num_envs())) {
    spdlog::error("{}: ignoring the saved state {}: it is of {}", name_, path.string(), *misfit);
    saved_.reset();
    return;
  }
  if (saved_->has_policy()) {
    try {
      policy_.emplace(saved_->policy());
      policy_weights_ = saved_->policy();
    } catch (const std::invalid_argument& error) {
      spdlog::error("{}: the saved policy does not load: {}", name_, error.what());
    }
  }
}

bool ActorService::Stopped() const {
  return context_.stop.load() || core_.stop_requested() || core_.cut().has_value();
}

void ActorService::DrainInputs() {
  while (auto control = control_.Poll()) HandleControl(control->message);
  while (auto credit = credit_.Poll()) HandleCredit(credit->message);
  // Only the newest weights matter; older ones are not worth loading.
  std::optional<wire::Received<msg::PolicyWeights>> newest;
  while (auto weights = weights_.Poll()) newest = std::move(weights);
  if (newest) HandleWeights(std::move(*newest));
}

void ActorService::HandleControl(const msg::Control& control) {
  if (control.command() == msg::Control::COMMAND_STOP)
    spdlog::info("{}: STOP received ({})", name_, control.reason());
  else if (control.command() == msg::Control::COMMAND_CUT)
    spdlog::info("{}: the learner cut the run after update {}", name_, control.update());
  core_.OnControl(control);
}

void ActorService::HandleCredit(const msg::Credit& credit) {
  if (credit.actor_id() != actor_id_) return;
  switch (core_.Classify(credit, collector_.steps())) {
    case ActorCore::CreditKind::kFirst:
      Reconcile(credit);
      break;
    case ActorCore::CreditKind::kRestartedReplay:
      CatchUpRestartedReplay(credit);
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
  core_.AcceptCredit(credit, Clock::now());
}

void ActorService::Reconcile(const msg::Credit& credit) {
  const uint64_t have = credit.actor_inserted();
  if (saved_) {
    const state::ActorState saved = std::move(*saved_);
    saved_.reset();
    if (std::optional<Resumption> resumption = PlanResume(saved, have)) {
      try {
        const int fresh = collector_.RestoreState(CollectorStateFromProto(saved));
        core_.Adopt(saved.sent(), collector_.steps(), std::move(resumption->log));
        episodes_ended_ = saved.episodes();
        spdlog::info(
            "{}: resumed from its saved state ({}): {} steps, {} of them sent again, {} "
            "environments on a fresh episode",
            name_,
            saved.cut_update() > 0 ? "cut after update " + std::to_string(saved.cut_update())
                                   : std::string("saved when stopped"),
            saved.steps(), saved.sent() - have, fresh);
        Resend(resumption->missing);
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

void ActorService::CatchUpRestartedReplay(const msg::Credit& credit) {
  const uint64_t have = credit.actor_inserted();
  const uint64_t sent = core_.sent();
  if (std::optional<std::vector<msg::TransitionBatch>> missing = core_.Missing(have)) {
    spdlog::warn("{}: the replay restarted holding {} of the {} transitions sent; sending {} again",
                 name_, have, sent, sent - have);
    Resend(*missing);
    transitions_.Publish(core_.Report());
    return;
  }
  spdlog::warn(
      "{}: the replay restarted holding {} of the {} transitions sent, more than the resend log "
      "keeps; continuing from there with fresh episodes",
      name_, have, sent);
  StartOverAt(have);
}

void ActorService::StartOverAt(uint64_t have) {
  spdlog::info("{}: continuing after {} steps already in the replay", name_, have);
  if (collector_.steps() > 0) collector_ = Collector(context_.config, actor_id_);
  collector_.ResumeAt(have);
  pending_.Clear();
  core_.StartOverAt(have);
}

void ActorService::ResendIfStuck() {
  const std::optional<ActorCore::Resend> resend = core_.ResendIfStuck(Clock::now());
  if (!resend) return;
  if (!resend->batches.empty()) {
    const uint64_t resent_before = core_.resent();
    Resend(resend->batches);
    ++resends_;
    resend_log_.Add("resends (unacknowledged for " +
                    std::to_string(ActorCore::kResendAfter.count()) + " s)");
    resend_log_.Add("transitions sent again", core_.resent() - resent_before);
  }
  transitions_.Publish(resend->report);
}

std::optional<std::string> ActorService::ReplayLost(Clock::time_point now) const {
  const std::optional<Clock::duration> silence = core_.CreditSilence(now);
  if (!silence || *silence < options_.replay_lost_after) return std::nullopt;
  return fmt::format(
      "{}: no credit from the replay for {:.0f} s (it republishes it every 0.2 s): the replay, "
      "or the network to its host, is taken for lost; the actor stops after {} steps ({} sent)",
      name_, Seconds(*silence), collector_.steps(), core_.sent());
}

void ActorService::Resend(const std::vector<msg::TransitionBatch>& batches) {
  if (batches.empty()) return;
  // Waits no longer than the replay may stay silent before it is taken for lost.
  const Clock::duration wait = options_.replay_lost_after -
                               core_.CreditSilence(Clock::now()).value_or(Clock::duration::zero());
  if (!wire::WaitForMatched(transitions_, 1, std::max<Clock::duration>(wait, kPollInterval))) {
    throw std::runtime_error(ReplayLost(Clock::now())
                                 .value_or(name_ + ": no replay reader on '" +
                                           wire::kTransitionsTopic.name + "' to send " +
                                           std::to_string(batches.size()) + " batches again to"));
  }
  for (const msg::TransitionBatch& batch : batches) transitions_.Publish(batch);
  core_.CountResent(batches);
}

void ActorService::HandleWeights(wire::Received<msg::PolicyWeights> weights) {
  const msg::PolicyWeights& message = weights.message;
  const EnvSpec& spec = collector_.spec();
  try {
    RequireSpaces(message, spec.obs_dim, spec.act_dim, spec.name);
    if (policy_) {
      if (message.version() < policy_->version()) {
        spdlog::warn("{}: weights went back from version {} to {} (learner restarted?)", name_,
                     policy_->version(), message.version());
      }
      policy_->Load(message);
    } else {
      policy_.emplace(message);
    }
  } catch (const std::invalid_argument& error) {
    // Keeps acting with the policy it has (Load leaves it unchanged on a throw): one bad
    // message on the weights topic must not end the actor.
    ++weights_rejected_;
    spdlog::error("{}: weights version {} from {} rejected: {}", name_, message.version(),
                  weights.sender, error.what());
    return;
  }
  policy_weights_ = std::move(weights.message);
}

bool ActorService::AwaitFirstWeights() {
  const Clock::time_point started = Clock::now();
  Clock::time_point last_log = started;
  for (;;) {
    DrainInputs();
    if (Stopped()) return false;
    if (policy_) {
      spdlog::info("{}: policy version {} after {:.2f} s", name_, policy_->version(),
                   Seconds(Clock::now() - started));
      return true;
    }
    if (auto weights = weights_.Take(kPollInterval)) HandleWeights(std::move(*weights));
    // Heard while it waits: the replay takes an actor it never hears for lost.
    if (Clock::now() - last_stats_ >= kStatsInterval) PublishStats(Clock::now());
    if (!policy_ && Clock::now() - last_log >= kLogInterval) {
      last_log = Clock::now();
      spdlog::info("{}: waiting for weights on '{}' ({:.0f} s)", name_, wire::kWeightsTopic.name,
                   Seconds(last_log - started));
    }
  }
}

bool ActorService::AwaitReplayReader() {
  const Clock::time_point started = Clock::now();
  Clock::time_point last_log = started;
  while (!wire::WaitForMatched(transitions_, 1, kPollInterval)) {
    DrainInputs();
    if (Stopped()) return false;
    const Clock::time_point now = Clock::now();
    if (now - last_stats_ >= kStatsInterval) PublishStats(now);
    if (now - started >= kReaderTimeout) {
      throw std::runtime_error(name_ + ": no reader matched on '" + wire::kTransitionsTopic.name +
                               "' within " + std::to_string(kReaderTimeout.count()) +
                               " s (is the replay running?)");
    }
    if (now - last_log >= kLogInterval) {
      last_log = now;
      spdlog::info("{}: waiting for the replay's reader on '{}' ({:.0f} s)", name_,
                   wire::kTransitionsTopic.name, Seconds(now - started));
    }
  }
  return true;
}

void ActorService::BeginWait(WaitTally::Wait wait) {
  if (waits_.waiting() == wait) return;
  waits_.End(Clock::now());
  Flush();
  waits_.Begin(wait, Clock::now());
}

void ActorService::EndWait() { waits_.End(Clock::now()); }

void ActorService::Run() {
  if (!AwaitFirstWeights() || !AwaitReplayReader()) {
    if (core_.cut() || (context_.stop.load() && options_.save_on_stop))
      Suspend("before its first step");
    return;
  }
  const RunProtocol& protocol = core_.protocol();
  spdlog::info(
      "{}: stepping {} x '{}' (learning_starts {}, updates_per_step {}, "
      "max_weight_lag {}, total updates {})",
      name_, collector_.num_envs(), collector_.spec().name, protocol.learning_starts(),
      protocol.updates_per_step(), protocol.max_weight_lag(), protocol.total_updates());
  for (;;) {
    DrainInputs();
    const Clock::time_point now = Clock::now();
    if (const std::optional<std::string> lost = ReplayLost(now)) throw std::runtime_error(*lost);
    if (now - last_stats_ >= kStatsInterval) PublishStats(now);
    resend_log_.LogIfDue(now);
    switch (core_.Decide(collector_.steps(), policy_->version(), context_.stop.load(),
                         options_.save_on_stop)) {
      case ActorCore::Next::kSuspend:
        Suspend(core_.cut() ? "cut" : "stopped by the host");
        return;
      case ActorCore::Next::kStop:
        EndWait();
        spdlog::info("{}: stopped after {} steps ({} sent)", name_, collector_.steps(),
                     core_.sent());
        return;
      case ActorCore::Next::kFinish:
        // Not the end of the role: credit taken back from a lost actor may still come.
        if (!finished_) Finish();
        ResendIfStuck();
        if (auto credit = credit_.Take(kPollInterval)) HandleCredit(credit->message);
        continue;
      case ActorCore::Next::kWaitForCredit:
        BeginWait(WaitTally::Wait::kCredit);
        ResendIfStuck();
        if (auto credit = credit_.Take(kPollInterval)) HandleCredit(credit->message);
        continue;
      case ActorCore::Next::kWaitForWeights:
        BeginWait(WaitTally::Wait::kWeights);
        ResendIfStuck();
        if (auto weights = weights_.Take(kPollInterval)) HandleWeights(std::move(*weights));
        continue;
      case ActorCore::Next::kStep:
        if (finished_) {
          finished_ = false;
          spdlog::info(
              "{}: more credit after the budget was used (taken back from a lost actor): "
              "stepping on from {} steps",
              name_, collector_.steps());
        }
        EndWait();
        StepEnvironments();
        continue;
    }
  }
}

void ActorService::StepEnvironments() {
  const ActorCore::StepPlan plan = core_.PlanStep(collector_.steps(), collector_.num_envs());
  const uint64_t steps_before = collector_.steps();
  collector_.Step(*policy_, plan.count, plan.uniform, pending_, ended_);
  const bool due = core_.FlushDue(steps_before, pending_.count(), Clock::now());
  if (!ended_.empty()) {
    Flush();
    for (const msg::EpisodeSummary& summary : ended_) episodes_.Publish(summary);
    episodes_ended_ += ended_.size();
  } else if (due) {
    Flush();
  }
}

void ActorService::Flush() {
  std::optional<msg::TransitionBatch> batch = core_.Seal(std::move(pending_), collector_.steps());
  pending_.Clear();
  if (!batch) return;
  transitions_.Publish(*batch);
  const int act_dim = collector_.spec().act_dim;
  for (int i = 0; i < batch->blame_size(); ++i) blamed_[i % act_dim] += batch->blame(i) != 0;
}

void ActorService::Suspend(const char* why) {
  EndWait();
  if (!core_.credit()) {
    // Not one step in this start: whatever state was saved before still stands.
    spdlog::info("{}: {} before the replay's first credit; nothing to save", name_, why);
    return;
  }
  collector_.ReleaseHeld(pending_);
  Flush();
  if (!transitions_.WaitForAcknowledgments(kAckTimeout))
    spdlog::warn("{}: the replay did not acknowledge the last transitions within {} s", name_,
                 kAckTimeout.count());
  SaveState();
  PublishStats(Clock::now());
  spdlog::info("{}: {} after {} steps ({} sent)", name_, why, collector_.steps(), core_.sent());
}

void ActorService::SaveState() {
  const std::filesystem::path path = ActorStatePath(context_.run_dir, actor_id_);
  try {
    WriteActorState(MakeSavedState(context_.config.run_id(), actor_id_, collector_.spec(), core_,
                                   collector_.SaveState(), episodes_ended_, policy_weights_),
                    path);
    spdlog::info("{}: state saved to {}", name_, path.string());
  } catch (const std::exception& error) {
    spdlog::error("{}: state not saved: {}", name_, error.what());
  }
}

void ActorService::Finish() {
  finished_ = true;
  EndWait();
  collector_.ReleaseHeld(pending_);
  Flush();
  PublishStats(Clock::now());
  if (!transitions_.WaitForAcknowledgments(kAckTimeout)) {
    spdlog::warn("{}: the replay did not acknowledge the last transitions within {} s", name_,
                 kAckTimeout.count());
  }
  spdlog::info(
      "{}: budget exhausted after {} steps ({} sent, {} episodes); waiting for the run's end "
      "(or for credit handed back from a lost actor)",
      name_, collector_.steps(), core_.sent(), episodes_ended_);
}

void ActorService::PublishStats(Clock::time_point now) {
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
  values[stats::kCreditGaps] = static_cast<double>(credit_.stats().gaps);
  values["weights_superseded"] = static_cast<double>(weights_.stats().superseded);
  values["weights_rejected"] = static_cast<double>(weights_rejected_);
  stats_.Publish(stats);
  last_stats_ = now;
  steps_at_last_stats_ = steps;
}

}  // namespace unthrottle::actors
