#pragma once
// The learner role: requests batches from the replay, applies U gradient steps through the
// configured backend, and publishes weights, evaluation snapshots, checkpoints and stats,
// following the run protocol (docs/ARCHITECTURE.md "The run protocol"):
//
// - At start: weights version 0 on `weights`; EvalSnapshot{env_step 0} if eval.eval_at_start.
//   U = T > ls ? floor((T - ls) * ups) : 0 updates in total; U == 0 publishes the final
//   snapshot at once.
// - sac.prefetch SampleRequests in flight, indices 1..U, each requested once. Batches are
//   applied strictly in index order (out-of-order arrivals wait), so a run is deterministic
//   whatever the arrival order.
// - After update k (batch env_steps E): weights version k every sac.weights_every updates and
//   after update U; an EvalSnapshot{env_step = m * eval_every, update k} for each multiple
//   m * eval_every <= E not yet snapshotted and below T (the final snapshot stands for T);
//   a checkpoint every sac.checkpoint_every updates (a failed write is logged and counted,
//   "checkpoint_failures"; training goes on).
// - After update U: EvalSnapshot{final, env_step = T, update U}, a checkpoint, and Run returns.
// - A batch with wrong sizes or a non-finite value is rejected: counted ("rejected_batches"),
//   logged, and no gradient step is applied for it, but its index k counts as done (weights
//   version k, snapshots and checkpoints follow as for any k). Why not a replacement batch:
//   the replay serves each index once (a repeated index is ignored as stale), and a new index
//   beyond U is never served (it needs more than T transitions), so either would stall the
//   run; and in lockstep the actor needs version k before the replay can serve k + 1. The
//   replay already refuses non-finite transitions at insertion, so this is a last guard; the
//   run's stats show "applied_updates" = U - rejected. More than
//   Trainer::kMaxConsecutiveRejections rejections in a row end the role with an error (a
//   replay that serves only garbage). The step itself is Trainer (train_step.h), shared with
//   serial mode.
// - Stats about once per second: counters, throughput and the mean diagnostics since the
//   previous publication (learner/learner_stats.h, learner/diagnostics.h).
// - Stops on Control STOP: writes a checkpoint and returns. Control CHECKPOINT writes one at
//   once.
// - After update k, in this order: the next request, the evaluation snapshots, the periodic
//   checkpoint, the weights. (Snapshots before weights: see the cut.)
//
// Resume and faults (deploy/run_folder.h "resume state"):
// - The cut. Control SUSPEND or ctx.stop (a signal in process mode) asks for a consistent
//   cut: after the next update k, before weights version k are published, the learner waits
//   (at most LearnerCore::kCutAckWait, while an evaluator is there) until its snapshots are
//   evaluated, writes checkpoint k, publishes Control CUT{update k} and returns. In lockstep
//   nothing moves then: the replay has served exactly k requests and holds ls + k transitions, and
//   the actor has sent them all and waits for version k; each writes its state on CUT. When
//   no update comes, it cuts where it is: after LearnerCore::kCutIdle once the replay's reader is
//   gone (stopped by the same signal), else after LearnerCore::kCutIdleMax.
// - Evaluation acknowledgments: every published snapshot is kept until an EvalResult for its
//   (env_step, final) arrives on `eval_results`, and published again every LearnerCore::kEvalResend
//   while an evaluator is matched (a restarted evaluator missed it; the evaluator ignores repeats).
//   Once an evaluator has been seen, Run returns after the final snapshot only when all are
//   acknowledged (or on STOP / ctx.stop). Unacknowledged snapshots go into the checkpoint.
// - With restore, the newest checkpoint of the run (learner/checkpoint_file.h) is loaded instead of
//   the warm start: done = its request_index, env steps and the evaluation schedule follow
//   from it, its unacknowledged snapshots are published again, and the weights of version
//   done are published when the rule above says so. The first requests, done + 1 ..
//   done + prefetch, and all later ones are marked repeat (replay/replay_core.h): a replay
//   that served them already serves them again.
// - Outstanding requests are sent again, marked repeat, as soon as a new reader appears on
//   `sample_requests` (a restarted replay lost them), and when no batch came for
//   LearnerCore::kRequestResend (a replay that has them pending ignores the repeat).
// - The replay lost: no sample batch and no stats from it (it publishes stats about once a
//   second, also while it waits) for replay_lost_after (dds.replay_learner_lost_after_s, 60 s)
//   while updates are still to do means its process or the network to its host is gone, and
//   the run cannot go on (LearnerCore::ReplayLost). The learner writes a checkpoint, publishes
//   Control STOP with the reason (every role that hears it ends; the launcher reports it as
//   the run's error), and Run throws std::runtime_error with the same message.
//   deploy/dds/README.md "Network faults" says why 60 s.
//
// Checkpoints go to <run_dir>/checkpoints/learner-<k>.ckpt (k = indices done in this run).
//
// What the learner decides (the request window, the order of batches, what follows index k,
// the snapshots awaiting acknowledgment, when to cut) is LearnerCore (learner_core.h), tested
// without DDS; the evaluator's topics and the waits for its acknowledgments are EvalChannel
// (eval_channel.h), `control` is ControlChannel (control_channel.h), the replay's heartbeat
// on `stats` is ReplayWatch (replay_watch.h), the stats are LearnerStats (learner_stats.h)
// and the discovery waits DiscoveryWait (common/discovery_wait.h); this service is the loop
// around them, the backend and the wire.

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>

#include "common/role_context.h"
#include "common/run_config.h"
#include "learner/backend.h"
#include "learner/checkpoint_file.h"
#include "learner/control_channel.h"
#include "learner/eval_channel.h"
#include "learner/learner_core.h"
#include "learner/learner_stats.h"
#include "learner/replay_watch.h"
#include "learner/train_step.h"
#include "proto/wire/pubsub.h"
#include "proto/wire/topics.h"
#include "unthrottle/checkpoint.pb.h"
#include "unthrottle/messages.pb.h"

namespace unthrottle::learner {

struct LearnerServiceOptions {
  // Continue from the run's newest checkpoint (above); start afresh when there is none.
  bool restore = false;
  // No batch and no stats from the replay for this long: the replay is taken for lost (above).
  // dds.replay_learner_lost_after_s where the options are built from the config
  // (learner/main.cc, deploy/embedded_host.cc).
  std::chrono::steady_clock::duration replay_lost_after =
      ReplayLearnerLostAfter(config::RunConfig::default_instance());
};

class LearnerService {
 public:
  // How long the first publish on a data topic waits for its reader to match.
  static constexpr std::chrono::seconds kMatchTimeout{60};

  // Builds the backend (from the newest checkpoint when restoring, else from sac.warm_start
  // when set) and the endpoints. Throws std::invalid_argument on a bad configuration
  // (env.obs_dim / act_dim unset, bad sac fields), CheckpointError on a bad warm-start file
  // or a checkpoint of another run shape, WireError when an endpoint fails.
  explicit LearnerService(const RoleContext& context, LearnerServiceOptions options = {});

  // Runs the protocol above; returns when done or stopped. Throws on a wire failure, when a
  // reader never matches within kMatchTimeout, or when the replay is taken for lost (above).
  void Run();

 private:
  using Clock = std::chrono::steady_clock;

  // Hands the control messages (ControlChannel::Take) and the host's stop signal to the core
  // and writes a checkpoint on Control CHECKPOINT.
  void TakeControl();
  // When the replay is lost (ReplayWatch), ends the run as the header says and throws.
  void CheckReplay();
  // Waits until `matched()`, the readers of `peer` ("replay") on `topic`, is at least 1
  // (common/discovery_wait.h); false when stopped or suspended while waiting.
  bool WaitForReader(const std::string& peer, const wire::TopicSpec& topic,
                     const std::function<int()>& matched);
  // Stopped or suspended while waiting for a reader: the cut when one was asked for, else the
  // checkpoint. Run returns after it.
  void Halt();
  // Trains on the batch for index k = core_.done() (or rejects it) and does what follows it;
  // cuts the run instead of publishing weights k when a suspend is asked for.
  void Apply(const msg::SampleBatch& batch);
  void PublishWeights();
  // Adds a snapshot of the current weights to those awaiting evaluation.
  void QueueSnapshot(uint64_t env_step, bool final);
  // Publishes the queued ones (EvalChannel::Send, waiting for the evaluator's reader as
  // WaitForReader does); false when stopped or suspended while waiting.
  bool SendSnapshots();
  // `replay_readers`: the readers matched on sample_requests now.
  void ResendOutstandingRequests(int replay_readers);
  // The cut: acknowledgments, checkpoint, Control CUT.
  void Cut();
  void WriteCheckpoint(bool force = false);
  // Publishes the stats (LearnerStats) when due or `force`.
  void MaybePublishStats(bool force);

  const RoleContext& context_;
  const LearnerServiceOptions options_;
  // Loaded when restoring (before the backend is built from it).
  std::optional<ckpt::Checkpoint> restored_;
  Trainer trainer_;
  LearnerCore core_;

  wire::Publisher<msg::PolicyWeights> weights_;
  wire::Publisher<msg::SampleRequest> requests_;
  wire::Publisher<msg::Stats> stats_out_;
  wire::Subscriber<msg::SampleBatch> batches_;
  ControlChannel control_;
  // eval_snapshots and eval_results.
  EvalChannel eval_;
  ReplayWatch replay_;
  CheckpointWriter checkpoints_;

  bool requests_matched_ = false;
  LearnerStats stats_;
};

}  // namespace unthrottle::learner
