#include "actors/actor_service.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>

#include "actors/actor_state_store.h"
#include "common/discovery_wait.h"
#include "common/seconds.h"
#include "proto/wire/topics.h"

namespace unthrottle::actors {
namespace {

using std::chrono::milliseconds;

// How long one blocking take waits before the loop looks at the other inputs again.
constexpr milliseconds kPollInterval{10};
constexpr std::chrono::seconds kStatsInterval{1};
// The discovery wait for the replay's reader; processes of one run start within seconds.
constexpr std::chrono::seconds kReaderTimeout{60};
// How long the last batch may take to be acknowledged before Run returns anyway.
constexpr std::chrono::seconds kAckTimeout{10};

}  // namespace

ActorService::ActorService(const RoleContext& context, uint32_t actor_id,
                           ActorServiceOptions options)
    : context_(context),
      options_(options),
      actor_(context.config, actor_id, Clock::now()),
      transitions_(context.participant, wire::kTransitionsTopic),
      episodes_(context.participant, wire::kEpisodesTopic),
      stats_(context.participant, wire::kStatsTopic),
      weights_(context.participant, wire::kWeightsTopic),
      credit_(context.participant, wire::kCreditTopic),
      control_(context.participant, wire::kControlTopic),
      last_stats_(Clock::now()) {
  if (options_.restore) RestoreFromRunFolder(context.run_dir, actor_);
}

void ActorService::DrainInputs() {
  // Before the credit: a catch-up published after the new replay's reader matched reaches it
  // and need not go out again.
  Publish(actor_.OnReplayReaders(transitions_.MatchedReaders(), Clock::now()));
  while (auto control = control_.Poll()) actor_.OnControl(control->message);
  while (auto credit = credit_.Poll()) HandleCredit(credit->message);
  // Only the newest weights matter; older ones are not worth loading.
  std::optional<wire::Received<msg::PolicyWeights>> newest;
  while (auto weights = weights_.Poll()) newest = std::move(weights);
  if (newest) actor_.OnWeights(std::move(newest->message), newest->sender);
}

void ActorService::HandleCredit(const msg::Credit& credit) {
  Publish(actor_.OnCredit(credit, Clock::now()));
}

void ActorService::Publish(const Actor::Out& out) {
  if (!out.resent.empty()) {
    // Waits no longer than the replay may stay silent before it is taken for lost.
    const Clock::duration wait =
        options_.replay_lost_after -
        actor_.core().CreditSilence(Clock::now()).value_or(Clock::duration::zero());
    if (!wire::WaitForMatched(transitions_, 1, std::max<Clock::duration>(wait, kPollInterval))) {
      throw std::runtime_error(
          actor_.ReplayLost(Clock::now(), options_.replay_lost_after)
              .value_or(actor_.name() + ": no replay reader on '" + wire::kTransitionsTopic.name +
                        "' to send " + std::to_string(out.resent.size()) + " batches again to"));
    }
    for (const msg::TransitionBatch& batch : out.resent) transitions_.Publish(batch);
  }
  for (const msg::TransitionBatch& batch : out.transitions) transitions_.Publish(batch);
  for (const msg::EpisodeSummary& summary : out.episodes) episodes_.Publish(summary);
}

bool ActorService::KeepWaiting() {
  DrainInputs();
  if (actor_.Stopped(context_.stop.load())) return false;
  // Heard while it waits: the replay takes an actor it never hears for lost.
  if (Clock::now() - last_stats_ >= kStatsInterval) PublishStats(Clock::now());
  return true;
}

bool ActorService::AwaitFirstWeights() {
  const Clock::time_point started = Clock::now();
  const DiscoveryWait::Spec first_weights{actor_.name(), "weights", wire::kWeightsTopic.name,
                                          /*timeout=*/std::nullopt, /*hint=*/""};
  const bool came = WaitUntil(first_weights, [this] {
    if (!KeepWaiting()) return WaitStep::kStopped;
    if (actor_.has_policy()) return WaitStep::kCame;
    if (auto weights = weights_.Take(kPollInterval))
      actor_.OnWeights(std::move(weights->message), weights->sender);
    return WaitStep::kWaiting;
  });
  if (came)
    spdlog::info("{}: policy version {} after {:.2f} s", actor_.name(), actor_.policy_version(),
                 Seconds(Clock::now() - started));
  return came;
}

bool ActorService::AwaitReplayReader() {
  const DiscoveryWait::Spec replay_reader{actor_.name(), "the replay's reader",
                                          wire::kTransitionsTopic.name, kReaderTimeout,
                                          "is the replay running?"};
  return WaitUntil(replay_reader, [this] {
    if (wire::WaitForMatched(transitions_, 1, kPollInterval)) return WaitStep::kCame;
    return KeepWaiting() ? WaitStep::kWaiting : WaitStep::kStopped;
  });
}

void ActorService::AwaitAcknowledgments() {
  if (!transitions_.WaitForAcknowledgments(kAckTimeout)) {
    spdlog::warn("{}: the replay did not acknowledge the last transitions within {} s",
                 actor_.name(), kAckTimeout.count());
  }
}

void ActorService::Wait(WaitTally::Wait wait) {
  Publish(actor_.BeginWait(wait, Clock::now()));
  Publish(actor_.ResendIfStuck(Clock::now()));
}

void ActorService::Run() {
  if (!AwaitFirstWeights() || !AwaitReplayReader()) {
    if (actor_.core().cut() || (context_.stop.load() && options_.save_on_stop))
      Suspend("before its first step");
    return;
  }
  const RunProtocol& protocol = actor_.core().protocol();
  spdlog::info(
      "{}: stepping {} x '{}' (learning_starts {}, updates_per_step {}, "
      "max_weight_lag {}, total updates {})",
      actor_.name(), actor_.collector().num_envs(), actor_.collector().spec().name,
      protocol.learning_starts(), protocol.updates_per_step(), protocol.max_weight_lag(),
      protocol.total_updates());
  for (;;) {
    DrainInputs();
    const Clock::time_point now = Clock::now();
    if (const std::optional<std::string> lost = actor_.ReplayLost(now, options_.replay_lost_after))
      throw std::runtime_error(*lost);
    if (now - last_stats_ >= kStatsInterval) PublishStats(now);
    actor_.LogResendsIfDue(now);
    switch (actor_.Decide(context_.stop.load(), options_.save_on_stop)) {
      case ActorCore::Next::kSuspend:
        Suspend(actor_.core().cut() ? "cut" : "stopped by the host");
        return;
      case ActorCore::Next::kStop:
        actor_.EndWait(Clock::now());
        spdlog::info("{}: stopped after {} steps ({} sent)", actor_.name(), actor_.steps(),
                     actor_.core().sent());
        return;
      case ActorCore::Next::kFinish:
        // Not the end of the role: credit taken back from a lost actor may still come.
        if (!actor_.finished()) Finish();
        Publish(actor_.ResendIfStuck(Clock::now()));
        if (auto credit = credit_.Take(kPollInterval)) HandleCredit(credit->message);
        continue;
      case ActorCore::Next::kWaitForCredit:
        Wait(WaitTally::Wait::kCredit);
        if (auto credit = credit_.Take(kPollInterval)) HandleCredit(credit->message);
        continue;
      case ActorCore::Next::kWaitForWeights:
        Wait(WaitTally::Wait::kWeights);
        if (auto weights = weights_.Take(kPollInterval))
          actor_.OnWeights(std::move(weights->message), weights->sender);
        continue;
      case ActorCore::Next::kStep:
        Publish(actor_.Step(Clock::now()));
        continue;
    }
  }
}

void ActorService::Suspend(const char* why) {
  const Actor::Out out = actor_.Suspend(Clock::now());
  if (!actor_.core().credit()) {
    // Not one step in this start: whatever state was saved before still stands.
    spdlog::info("{}: {} before the replay's first credit; nothing to save", actor_.name(), why);
    return;
  }
  Publish(out);
  AwaitAcknowledgments();
  if (!SaveToRunFolder(context_.run_dir, actor_)) {
    // The windows' transitions live only in the state that was not written.
    Publish(actor_.ReleaseHeld());
    AwaitAcknowledgments();
  }
  PublishStats(Clock::now());
  spdlog::info("{}: {} after {} steps ({} sent)", actor_.name(), why, actor_.steps(),
               actor_.core().sent());
}

void ActorService::Finish() {
  Publish(actor_.Finish(Clock::now()));
  PublishStats(Clock::now());
  AwaitAcknowledgments();
  spdlog::info(
      "{}: budget exhausted after {} steps ({} sent, {} episodes); waiting for the run's end "
      "(or for credit handed back from a lost actor)",
      actor_.name(), actor_.steps(), actor_.core().sent(), actor_.episodes_ended());
}

void ActorService::PublishStats(Clock::time_point now) {
  stats_.Publish(actor_.TakeStats(now, credit_.stats(), weights_.stats()));
  last_stats_ = now;
}

}  // namespace unthrottle::actors
