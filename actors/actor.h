#pragma once
// One actor without the wire: its environments (Collector), its protocol decisions
// (ActorCore), the batch being filled, the policy it acts with, the saved state it resumes
// from, its waits and its stats. Given a credit, weights, a control message, the number of
// readers on `transitions` and the time, it decides what to do next and returns what to
// publish; the actor role (actor_service.h, which states the protocol this follows) takes from
// the wire, calls it and publishes. So reconcile, the catch-up of a restarted replay, starting
// over, the resends and suspend are tested without DDS (tests/actors/actor_test.cc).
//
// Outputs are Out values, published in their order: `resent` (batches sent again; they go out
// once a replay reader is matched, since a reliable writer drops what no reader matched),
// then `transitions`, then `episodes`. Batches handed out count as sent (and resent ones as
// resent) when they are returned. Decisions and recoveries are logged as "actor/<id>: ...".
//
// Cost: Step runs the policy once and steps up to K environments (Collector::Step); the
// resends copy the batches the replay lacks (bounded by ActorCore::kResendLogBytes); the rest
// is O(1) besides what it logs. Not thread-safe.

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "actors/actor_core.h"
#include "actors/actor_state.pb.h"
#include "actors/collector.h"
#include "actors/policy/eigen_policy.h"
#include "actors/wait_tally.h"
#include "common/interval_tally.h"
#include "proto/wire/raw_endpoint.h"
#include "unthrottle/config.pb.h"
#include "unthrottle/messages.pb.h"

namespace unthrottle::actors {

class Actor {
 public:
  using Clock = std::chrono::steady_clock;

  // What to publish, in this order (above).
  struct Out {
    std::vector<msg::TransitionBatch> resent;       // on `transitions`, once a reader is matched
    std::vector<msg::TransitionBatch> transitions;  // on `transitions`
    std::vector<msg::EpisodeSummary> episodes;      // on `episodes`
  };

  // Whether a batch also goes out once its oldest unreported step waited actor.flush_ms
  // (kOn: the role's rule 7, actor_service.h), or only when it holds actor.flush_transitions,
  // an episode ended or a wait begins (kOff: serial mode, whose batches are then the same in
  // every run; the clock stands still, so actor.flush_ms = 0 still sends every step).
  enum class FlushClock { kOn, kOff };

  // actor.envs_per_actor environments of a validated `config` for actor `actor_id`, started
  // at `now` (the stats count from it). Throws std::invalid_argument on an actor id outside
  // actor.num_actors, on environments that do not fit config.env, and on a learning_starts
  // below what the blame windows may hold back (HeldBackProblem).
  Actor(const config::RunConfig& config, uint32_t actor_id, Clock::time_point now,
        FlushClock flush_clock = FlushClock::kOn);

  // Restoring: `saved` (read from `from`, named in the log) is applied at the first credit
  // when it is of this run's actor and fits what the replay holds (actor_service.h "Resume
  // and faults"); its policy is loaded at once. A state of another run, actor, environment or
  // size is logged and ignored, and so is a policy in it that does not load.
  void Restore(state::ActorState saved, const std::string& from);

  // Control STOP or CUT (others are ignored).
  void OnControl(const msg::Control& control);
  // A credit (for any actor: others' are ignored) that arrived at `now`. The first reconciles
  // with what the replay holds (the saved state, or the replay's count); one of a restarted
  // replay sends again what it lacks, or starts over from what it holds when the resend log no
  // longer reaches back; one taken back (this actor was declared lost) starts over.
  Out OnCredit(const msg::Credit& credit, Clock::time_point now);
  // Weights from `sender`: loaded when they fit the environment, else counted as rejected and
  // logged (the actor keeps the policy it has).
  void OnWeights(msg::PolicyWeights weights, const std::string& sender);
  // The readers matched on `transitions` at `now`. When they grew since the last call while a
  // restarted replay has not confirmed what was sent to it, what it lacks goes out again at
  // once: the catch-up may have gone only to the dead replay's reader, still matched until its
  // lease ends (ActorCore::ResendToNewReader). Call it before taking credit.
  Out OnReplayReaders(int readers, Clock::time_point now);

  // Whether the role should end: `host_stop` (the host's signal), Control STOP or CUT.
  bool Stopped(bool host_stop) const;
  // What to do next (ActorCore::Decide); needs a policy.
  ActorCore::Next Decide(bool host_stop, bool save_on_stop) const;

  // kWaitForCredit / kWaitForWeights: the pending batch (transitions and the report of the
  // steps taken) goes out when the wait begins; nothing when that wait is on already.
  Out BeginWait(WaitTally::Wait wait, Clock::time_point now);
  void EndWait(Clock::time_point now) { waits_.End(now); }
  // While it waits or is finished: what the replay lacks after ActorCore::kResendAfter without
  // progress, counted and tallied for the log (ActorCore::ResendIfStuck).
  Out ResendIfStuck(Clock::time_point now);
  // kStep: steps the environments the credit allows (uniformly while learning has not
  // started) and returns the batch when it is due (actor_service.h rule 7) with the summaries
  // of the episodes that ended.
  Out Step(Clock::time_point now);
  // kFinish, once: the blame windows are emptied (blame 0: the run ends, its episodes are
  // cut short) and everything goes out. The caller
  // waits for the replay's acknowledgment; kStep later (credit handed back) steps on.
  Out Finish(Clock::time_point now);
  // kSuspend (and a stop before the first step): sends everything but what the blame windows
  // hold (they are saved: a resumed run sends them when and as the uninterrupted one would);
  // nothing before the first credit (then there is nothing to save: SavedState is nullopt).
  Out Suspend(Clock::time_point now);
  // What a cut or a stop saves (actors/saved_state.h), or nullopt before the first credit.
  // Call after Suspend. Throws what MakeSavedState throws.
  std::optional<state::ActorState> SavedState() const;
  // After Suspend when its state could not be saved: the blame windows' transitions go out
  // with blame 0, as a run's end sends them, so that the replay still gets every step (the
  // next start continues from what the replay holds, with fresh episodes).
  Out ReleaseHeld();

  // Why the replay is taken for lost at `now`, after no credit for `lost_after`, or nullopt.
  std::optional<std::string> ReplayLost(Clock::time_point now, Clock::duration lost_after) const;
  // Logs the tally of resends once per IntervalTally::kInterval.
  void LogResendsIfDue(Clock::time_point now) { resend_tally_.LogIfDue(now); }
  // Stats{role "actor/<id>"} at `now` (the keys of actor_service.h's stats), with
  // `credit_received` and `weights_received` the receive counters of the role's subscribers of
  // those topics (zero without the wire); the rate counts from the previous call or the start.
  msg::Stats TakeStats(Clock::time_point now, const wire::ReceiveStats& credit_received,
                       const wire::ReceiveStats& weights_received);

  uint32_t actor_id() const { return actor_id_; }
  const std::string& name() const { return name_; }
  const ActorCore& core() const { return core_; }
  const Collector& collector() const { return collector_; }
  bool has_policy() const { return policy_.has_value(); }
  uint64_t policy_version() const { return policy_->version(); }
  uint64_t steps() const { return collector_.steps(); }
  bool finished() const { return finished_; }
  uint64_t episodes_ended() const { return episodes_ended_; }
  uint64_t resends() const { return resends_; }
  uint64_t weights_rejected() const { return weights_rejected_; }

 private:
  // At the first credit: applies the saved state, or continues from what the replay holds.
  void Reconcile(const msg::Credit& credit, Out& out);
  // The credit names a new replay instance: sends again what it lacks, or starts over there.
  void CatchUpRestartedReplay(const msg::Credit& credit, Out& out);
  // Continues from `have` transitions in the replay with fresh episodes.
  void StartOverAt(uint64_t have);
  // Hands out batches sent again and counts them.
  void AddResent(std::vector<msg::TransitionBatch> batches, Out& out);
  // A resend of what the replay lacks, counted and tallied as `why`.
  Out SendAgain(ActorCore::Resend resend, const std::string& why);
  // Seals the pending transitions with the report of the steps taken into `out`; nothing
  // when there is neither.
  void Flush(Out& out);

  const config::RunConfig config_;
  const uint32_t actor_id_;
  const std::string name_;  // "actor/<id>"
  const FlushClock flush_clock_;

  Collector collector_;
  ActorCore core_;  // after collector_: it takes the environment's spaces

  std::optional<EigenPolicy> policy_;
  std::optional<msg::PolicyWeights> policy_weights_;  // what policy_ was loaded from
  std::optional<state::ActorState> saved_;            // restoring: applied at the first credit

  msg::TransitionBatch pending_;
  std::vector<uint64_t> blamed_;  // per action dimension: transitions sent with blame 1
  std::vector<msg::EpisodeSummary> ended_;

  // Stats.
  const Clock::time_point started_;
  Clock::time_point last_stats_;
  uint64_t steps_at_last_stats_ = 0;
  uint64_t episodes_ended_ = 0;
  WaitTally waits_;
  uint64_t weights_rejected_ = 0;  // weights messages that failed the policy's checks
  bool finished_ = false;          // the budget is used (until more credit comes)
  uint64_t resends_ = 0;           // times batches the replay lacked were sent again
  IntervalTally resend_tally_;
};

}  // namespace unthrottle::actors
