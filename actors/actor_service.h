#pragma once
// The actor role (docs/ARCHITECTURE.md "The run protocol" and "Flow control"): K environments
// stepped with the latest policy, within the replay's credit and the weight-lag bound,
// transitions sent in batches with their blame bits.
//
// Per step of the loop, in this order:
// 1. Take what arrived: Control (STOP ends the role), Credit for this actor (the latest
//    counts), weights (the newest is loaded).
// 2. Done when ctx.stop or STOP: Run returns. When the credit says budget_exhausted and this
//    actor has taken all its credit, the blame windows are emptied (blame 0), everything is
//    sent, it waits (bounded) for the replay to acknowledge, and then it waits for STOP or
//    ctx.stop: the budget can grow again when the replay hands it the credit of an actor it
//    declared lost (replay/replay_service.h), and then the actor steps on.
// 3. Needs credit: own_steps < max_actor_steps. A step of K environments uses K steps of
//    credit; with fewer left it steps only that many environments (round-robin), so credit is
//    never exceeded and a lead below K cannot stall the run.
// 4. Needs a policy of version >= RunProtocol::RequiredVersion(est_global)
//    (common/run_protocol.h) with est_global = collected_total + (own_reported -
//    actor_collected).
// 5. Before blocking on 3 or 4 the pending batch is sent, with the report of the steps taken
//    (TransitionBatch.actor_steps) even when it holds no transition: the replay cannot serve
//    the learner (and the learner cannot publish the weights waited for) without it.
// 6. Steps: the first max(0, ls - est_collected) of the stepped environments act uniformly
//    (est_collected = collected_total + (own_steps - actor_collected): steps taken, reported
//    or not), the others sample from the policy; mean_action = tanh(mu) of the policy always.
// 7. Sends the pending batch when it holds actor.flush_transitions transitions, when its
//    oldest unreported step waited actor.flush_ms, and when an episode ended (after which its
//    EpisodeSummary goes on `episodes`).
// own_reported is the actor_steps of the last batch sent; collected_total and actor_collected
// come with the credit (replay/rate_limiter.h).
// About once a second it publishes Stats{role "actor/<id>"} on `stats` ("finished" = 1 while
// the budget is used), also while it waits: the replay takes an actor silent for 10 s for lost.
//
// Blame windows and flow control: for environments with failure semantics
// (EnvSpec.has_failures), each blame window holds up to actor.blame_history transitions of the
// running episode unsent (docs/ALGORITHM.md section 3). The run is paced by the steps the actors
// report, not by the transitions they sent, so the held-back ones never stall it: in lockstep
// the actor reports step ls + k before it waits, the replay serves update k from what has
// left the windows, and the learner's weights k let the actor go on. The first update needs
// one row to sample, so such an environment needs replay.learning_starts >= blame_history x
// envs_per_actor x num_actors (checked at construction). The toy environment has no
// failures and holds nothing back: there reported steps and sent transitions are the same.
//
// A restarted actor (its first credit reports actor_inserted > 0) continues its step count
// from actor_inserted.
//
// Lost peers: a credit of the same replay below both the previous one and the steps taken
// means the replay declared this actor lost and gave its credit away (it was silent for too
// long, a network cut): the steps beyond are refused there, and the actor continues from what
// the replay holds with fresh episodes. No credit at all for replay_lost_after
// (dds.replay_learner_lost_after_s, 60 s; the replay republishes it every 200 ms) means the replay
// or the network to it is gone: Run throws std::runtime_error saying so (the run cannot go on
// without the replay).
//
// Resume and faults (the run's state, deploy/run_folder.h):
// - Control CUT (the learner cut the run), and ctx.stop when save_on_stop is set: the pending
//   batch is sent, and the actor's state goes to <run_dir>/actor_state/actor-<id>.state
//   (actors/actor_state_file.h): collector state (environments mid-episode, or the seed and
//   actions of episodes they cannot save; the blame windows' held transitions, which stay
//   unsent; random streams, episode counters, steps), the policy it acts with, and the
//   batches the replay had not acknowledged. Then Run returns. Control STOP
//   saves nothing (the run is over).
// - With `restore`, that state is loaded at construction (its policy at once) and applied at
//   the first credit: when the replay holds exactly the state's transitions, or fewer and
//   the state's unacknowledged batches bring it up to them (sent again), the actor continues
//   exactly; otherwise it warns and continues from what the replay holds with fresh episodes.
// - Every batch sent stays in a ResendLog until the replay's snapshots cover it
//   (Credit.actor_persisted). When the credit names another replay instance (the replay was
//   restarted from its newest snapshot), the actor sends again what that replay lacks, or,
//   when the log no longer reaches back (its memory bound), continues from what the replay
//   holds with fresh episodes. When the readers on `transitions` grow after such a restart
//   and the replay does not hold everything yet, it sends what the replay lacks again at once:
//   the catch-up may have reached only the dead replay's reader, matched until its lease ends
//   (ActorCore::ResendToNewReader); a publish may still block until then, since the writer
//   keeps every sample for that reader (deploy/dds/README.md "Leases and dead readers").
//   While it waits, an actor whose sent transitions stay unacknowledged for
//   ActorCore::kResendAfter sends them again (the replay refuses repeats and holes,
//   replay/replay_core.h, so this never duplicates or skips). Such resends are expected under
//   load: counted on stats (resends, resent) and logged as one line per IntervalTally::kInterval.
//
// What the actor decides (the next action, the step's size, the batches' counts, what a
// restarted replay lacks, when to send again) is ActorCore (actor_core.h); the actor with its
// environments, policy, pending batch, recoveries and stats is Actor (actor.h), both tested
// without DDS. This service is the loop around Actor: it takes from the wire, calls it and
// publishes what it returns, reads and writes the actor's state in the run folder
// (actor_state_store.h), and does the waits that need the wire (the first weights and the
// replay's reader, common/discovery_wait.h; acknowledgments).

#include <chrono>
#include <cstdint>

#include "actors/actor.h"
#include "actors/wait_tally.h"
#include "common/role_context.h"
#include "common/run_config.h"
#include "proto/wire/pubsub.h"
#include "unthrottle/messages.pb.h"

namespace unthrottle::actors {

struct ActorServiceOptions {
  // Continue from the actor's saved state in the run folder (above).
  bool restore = false;
  // Save the state when ctx.stop ends the run. The process main sets it: there only
  // SIGINT/SIGTERM set ctx.stop.
  bool save_on_stop = false;
  // No credit for this long: the replay is taken for lost (above).
  // dds.replay_learner_lost_after_s where the options are built from the config
  // (actors/main.cc, deploy/embedded_host.cc); deploy/dds/README.md says why 60 s.
  std::chrono::steady_clock::duration replay_lost_after =
      ReplayLearnerLostAfter(config::RunConfig::default_instance());
};

class ActorService {
 public:
  // Makes the environments and endpoints (so that readers are discoverable before Run), and
  // reads the saved state when restoring (an unreadable or foreign one is logged and
  // ignored). Throws std::invalid_argument on a bad configuration (also learning_starts below
  // what the blame windows may hold back, above) and wire::WireError from DDS.
  ActorService(const RoleContext& context, uint32_t actor_id, ActorServiceOptions options = {});

  // Runs the actor until done (see above). Throws std::invalid_argument on weights that do
  // not fit the environment, std::runtime_error when no replay reader appears on
  // `transitions` within a minute or the replay is taken for lost, wire::WireError when a
  // publish fails.
  void Run();

 private:
  using Clock = std::chrono::steady_clock;

  // Takes everything that arrived, without blocking; notes a new replay reader first.
  void DrainInputs();
  void HandleCredit(const msg::Credit& credit);
  // Publishes `out` in its order; the batches sent again once the replay's reader is matched
  // (throws when it is not before the replay is taken for lost).
  void Publish(const Actor::Out& out);
  // While waiting: the start of the wait (flushing first) and the resend of what the replay
  // lacks (Actor::ResendIfStuck).
  void Wait(WaitTally::Wait wait);

  // The discovery waits (common/discovery_wait.h). One round's inputs: takes what arrived
  // and publishes the stats when due; false when stopped.
  bool KeepWaiting();
  // False when stopped before the first weights arrived.
  bool AwaitFirstWeights();
  // The run protocol's discovery rule for `transitions`: one reader (the replay).
  bool AwaitReplayReader();
  // Waits (bounded) for the replay to acknowledge what was sent.
  void AwaitAcknowledgments();

  void Finish();
  // Cut or stopped by the host: sends what is pending (the blame windows keep theirs), saves
  // the state.
  void Suspend(const char* why);
  void PublishStats(Clock::time_point now);

  const RoleContext& context_;
  const ActorServiceOptions options_;

  Actor actor_;
  wire::Publisher<msg::TransitionBatch> transitions_;
  wire::Publisher<msg::EpisodeSummary> episodes_;
  wire::Publisher<msg::Stats> stats_;
  wire::Subscriber<msg::PolicyWeights> weights_;
  wire::Subscriber<msg::Credit> credit_;
  wire::Subscriber<msg::Control> control_;
  Clock::time_point last_stats_;
};

}  // namespace unthrottle::actors
