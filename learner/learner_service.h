#pragma once
// The learner role: requests batches from the replay, applies U gradient steps through the
// configured backend, and publishes weights, evaluation snapshots, checkpoints and stats,
// following the run protocol (team brief "The run protocol"):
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
//   run's stats show "applied_updates" = U - rejected. More than kMaxConsecutiveRejections
//   rejections in a row end the role with an error (a replay that serves only garbage).
// - Stats about once per second: counters, throughput and the mean diagnostics since the
//   previous publication (learner/diagnostics.h).
// - Stops on ctx.stop or Control STOP: writes a checkpoint and returns. Control CHECKPOINT
//   writes one at once.
//
// Checkpoints go to <run_dir>/checkpoints/learner-<k>.ckpt (k = indices done in this run).

#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>

#include "common/role_context.h"
#include "learner/backend.h"
#include "learner/diagnostics.h"
#include "proto/wire/pubsub.h"
#include "unthrottle/messages.pb.h"

namespace unthrottle::learner {

// U of the run protocol.
uint64_t TotalUpdates(const config::RunConfig& config);

class LearnerService {
 public:
  static constexpr int kMaxConsecutiveRejections = 16;
  // How long the first publish on a data topic waits for its reader to match.
  static constexpr std::chrono::seconds kMatchTimeout{60};

  // Builds the backend (from sac.warm_start when set) and the endpoints. Throws
  // std::invalid_argument on a bad configuration (env.obs_dim / act_dim unset, bad sac
  // fields), CheckpointError on a bad warm-start file, WireError when an endpoint fails.
  explicit LearnerService(const RoleContext& context);

  // Runs the protocol above; returns when done or stopped. Throws on a wire failure or when
  // a reader never matches within kMatchTimeout.
  void Run();

 private:
  bool StopRequested();
  // Waits until `matched()` is at least 1; false when stopped while waiting.
  bool WaitForReader(const char* topic, const std::function<int()>& matched);
  void Request(uint64_t index);
  void Receive(msg::SampleBatch batch);
  // Trains on the batch for index done_ + 1 (or rejects it) and does what follows index k.
  void Apply(const msg::SampleBatch& batch);
  // The actor's weights as version done_, exported once per version.
  const msg::PolicyWeights& CurrentWeights();
  void PublishWeights();
  bool PublishSnapshot(uint64_t env_step, bool final);
  void WriteCheckpoint();
  void MaybePublishStats(bool force);

  const RoleContext& context_;
  std::unique_ptr<LearnerBackend> backend_;
  uint64_t total_updates_ = 0;
  int batch_size_ = 0;

  wire::Publisher<msg::PolicyWeights> weights_;
  wire::Publisher<msg::SampleRequest> requests_;
  wire::Publisher<msg::EvalSnapshot> snapshots_;
  wire::Publisher<msg::Stats> stats_;
  wire::Subscriber<msg::SampleBatch> batches_;
  wire::Subscriber<msg::Control> control_;

  bool stop_received_ = false;
  bool requests_matched_ = false;
  bool snapshots_matched_ = false;
  uint64_t done_ = 0;          // request indices done (k of the protocol)
  uint64_t applied_ = 0;       // of those, with a gradient step (not rejected)
  uint64_t next_request_ = 1;  // the next new index to request
  std::map<uint64_t, msg::SampleBatch> pending_;
  int consecutive_rejections_ = 0;
  uint64_t env_steps_ = 0;  // of the last applied batch
  uint64_t next_eval_multiple_ = 1;
  std::optional<uint64_t> last_checkpoint_;
  std::optional<msg::PolicyWeights> exported_;

  // Stats.
  std::chrono::steady_clock::time_point started_;
  std::chrono::steady_clock::time_point last_stats_;
  uint64_t applied_at_last_stats_ = 0;
  std::chrono::steady_clock::duration waiting_{0};
  uint64_t requests_sent_ = 0;
  uint64_t rejected_ = 0;
  uint64_t unexpected_ = 0;
  uint64_t weights_version_ = 0;
  uint64_t checkpoints_written_ = 0;
  uint64_t checkpoint_failures_ = 0;
  DiagnosticsAggregator diagnostics_;
};

}  // namespace unthrottle::learner
