#pragma once
// Everything an actor decides about the run protocol, without the wire and without the
// environments: what it does next (act, wait for credit or weights, finish, stop, suspend),
// how many environments a step may use, what a batch it sends says (actor_steps,
// sent_before), what the replay lacks after a restart and when to send again. The actor
// service (actor_service.h, which states the protocol) steps the environments, publishes
// what the core returns and feeds it what arrives.
//
// Counts, in this actor's transitions or steps: sent (own_sent), reported (own_reported, the
// actor_steps of the last batch out), and from the latest credit actor_inserted (what the
// replay holds), actor_collected (the steps it was told of), collected_total.
//
// Cost: O(1) per call except the resend log's (actors/resend_log.h). Not thread-safe.

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "actors/env.h"
#include "actors/resend_log.h"
#include "common/run_protocol.h"
#include "unthrottle/config.pb.h"
#include "unthrottle/messages.pb.h"

namespace unthrottle::actors {

class ActorCore {
 public:
  using Clock = std::chrono::steady_clock;
  // Bytes of acknowledged batches the resend log keeps at most. With replay.snapshot_every_s
  // = 0 nothing is persisted between cuts, and this bound is all the log keeps.
  static constexpr size_t kResendLogBytes = size_t{16} << 20;
  static constexpr std::chrono::seconds kResendAfter{5};

  enum class Next {
    kSuspend,  // Control CUT, or the host stopped it and it saves on stop
    kStop,     // Control STOP, or the host stopped it
    // The budget is used and this actor took all its credit. Not the end: credit that the
    // replay takes back from a lost actor may still come (then kStep again).
    kFinish,
    kWaitForCredit,   // no credit yet, or all of it taken
    kWaitForWeights,  // its policy is older than the protocol allows
    kStep,
  };

  // What a credit means for an actor that has one already, or not.
  enum class CreditKind {
    kFirst,            // the first: reconcile with what the replay holds
    kRestartedReplay,  // another replay instance: send again what it lacks
    // The same replay, less than before and below the steps the actor took: it declared
    // this actor lost and gave its credit to the others (replay/replay_core.h "Lost
    // actors"). The steps beyond it are refused: start over from what the replay holds.
    kTakenBack,
    kSame,
  };

  struct StepPlan {
    int count = 0;    // environments to step (round-robin), within the credit left
    int uniform = 0;  // of those, how many act uniformly (learning has not started)
  };

  // A send while waiting (ResendIfStuck): the batches the replay lacks, then the report of
  // the steps taken.
  struct Resend {
    std::vector<msg::TransitionBatch> batches;
    msg::TransitionBatch report;
  };

  // The protocol of a validated configuration and the spaces of the actor's environment.
  ActorCore(const config::RunConfig& config, uint32_t actor_id, int obs_dim, int act_dim);

  // Control STOP or CUT (others are ignored).
  void OnControl(const msg::Control& control);
  bool stop_requested() const { return stop_requested_; }
  std::optional<uint64_t> cut() const { return cut_; }

  // How a credit for this actor relates to the one it holds, with `steps` taken (call before
  // AcceptCredit).
  CreditKind Classify(const msg::Credit& credit, uint64_t steps) const;
  // Holds the credit (the latest counts) and lets the resend log drop what it acknowledges.
  void AcceptCredit(const msg::Credit& credit, Clock::time_point now);
  const std::optional<msg::Credit>& credit() const { return credit_; }
  // How long no credit has come by `now` (the replay republishes it every 200 ms); nullopt
  // before the first. The actor service takes the replay for lost past a limit.
  std::optional<Clock::duration> CreditSilence(Clock::time_point now) const;

  // What to do next, with `steps` taken and a policy of `policy_version`; `host_stop`: the
  // host asked the role to end; `save_on_stop`: it then saves its state.
  Next Decide(uint64_t steps, uint64_t policy_version, bool host_stop, bool save_on_stop) const;
  // For a kStep decision, with `num_envs` environments.
  StepPlan PlanStep(uint64_t steps, int num_envs) const;

  // Rule 7 of actor_service.h for a step just taken at `now`, with `steps_before` steps taken
  // before it: whether the pending batch of `pending` transitions goes out now because it
  // holds actor.flush_transitions or its oldest unreported step waited actor.flush_ms (an
  // episode's end sends it anyway). Call it after every step: it notes when the first
  // unreported step was taken.
  bool FlushDue(uint64_t steps_before, uint32_t pending, Clock::time_point now);

  // The batch to send with the steps taken so far (`pending`'s transitions and header
  // filled in), or nullopt when there is neither a transition nor an unreported step.
  // Counts it as sent and keeps it in the resend log.
  std::optional<msg::TransitionBatch> Seal(msg::TransitionBatch pending, uint64_t steps);
  // A batch without transitions reporting the steps reported so far (a restarted replay
  // may lack the last report).
  msg::TransitionBatch Report() const;
  // While waiting: the replay has held fewer transitions (or steps) than sent for
  // kResendAfter, and nothing was sent again for as long: what to send.
  std::optional<Resend> ResendIfStuck(Clock::time_point now);
  // The readers matched on `transitions` at `now`: when they grew since the last call while
  // the replay instance of the credit restarted (the credit named another instance) and has
  // not yet held everything sent and reported, what it lacks, at once. The catch-up that
  // followed the restarted replay's first credit may have reached only the dead replay's
  // reader, which stays matched until its lease ends (deploy/dds/README.md); without this it
  // would go out again only after kResendAfter. The first call only notes `replay_readers`.
  std::optional<Resend> ResendToNewReader(Clock::time_point now, int replay_readers);

  // What a replay holding `have` transitions of this actor lacks, oldest first; nullopt when
  // the log no longer reaches back there.
  std::optional<std::vector<msg::TransitionBatch>> Missing(uint64_t have) const {
    return log_.After(have);
  }
  // Continues from `have` transitions in the replay (fresh episodes, steps = have).
  void StartOverAt(uint64_t have);
  // Continues from a saved state: `sent` transitions, `steps` taken (all reported), and the
  // log of the batches its replay had not acknowledged.
  void Adopt(uint64_t sent, uint64_t steps, ResendLog log);
  // Counts transitions sent again.
  void CountResent(const std::vector<msg::TransitionBatch>& batches);

  // est_global for the required policy: collected_total + (reported - actor_collected).
  int64_t EstimatedGlobalReported() const;
  // est_collected for the uniform warm-up: collected_total + (steps - actor_collected).
  int64_t EstimatedGlobalCollected(uint64_t steps) const;
  // Updates between `policy_version` and the one the protocol would have by now (>= 0);
  // nullopt before the first credit.
  std::optional<int64_t> PolicyLag(uint64_t policy_version) const;

  const RunProtocol& protocol() const { return protocol_; }
  uint64_t sent() const { return sent_; }
  uint64_t reported() const { return reported_; }
  uint64_t resent() const { return resent_; }
  uint64_t started_over() const { return started_over_; }
  const ResendLog& log() const { return log_; }

 private:
  // Whether the credit says the replay lacks transitions or steps sent.
  bool ReplayLacks() const;
  // What the replay lacks, as sent again at `now`.
  Resend ResendAt(Clock::time_point now);

  const RunProtocol protocol_;
  const uint32_t flush_transitions_;   // actor.flush_transitions
  const Clock::duration flush_after_;  // actor.flush_ms
  const uint32_t actor_id_;
  const uint32_t obs_dim_;
  const uint32_t act_dim_;

  std::optional<msg::Credit> credit_;  // the latest for this actor
  bool stop_requested_ = false;        // Control STOP
  std::optional<uint64_t> cut_;        // Control CUT: the learner's update
  ResendLog log_{kResendLogBytes};
  uint64_t sent_ = 0;
  uint64_t reported_ = 0;
  Clock::time_point inserted_changed_;  // when the credit's actor_inserted last changed
  Clock::time_point credit_at_;         // when the latest credit came
  Clock::time_point unreported_since_;  // when the oldest step not reported yet was taken
  Clock::time_point last_resend_;
  std::optional<int> replay_readers_;  // at the last ResendToNewReader
  // A replay restarted and has not yet held everything sent and reported since.
  bool unconfirmed_restart_ = false;
  uint64_t resent_ = 0;        // transitions sent again
  uint64_t started_over_ = 0;  // times it continued from the replay with fresh episodes
};

// Why the first update of a run would find no row to sample, or nullopt: an environment with
// failures (EnvSpec.has_failures) holds up to actor.blame_history x envs_per_actor x num_actors
// transitions back in its blame windows (actor_service.h), so replay.learning_starts must be at
// least that when the run has updates.
std::optional<std::string> HeldBackProblem(const config::RunConfig& config, const EnvSpec& spec);

}  // namespace unthrottle::actors
