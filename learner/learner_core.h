#pragma once
// Everything the learner decides, without the wire and without the networks: which sample
// requests are out and which go out again, in which order batches are applied, what follows
// index k (the next request, evaluation snapshots, a checkpoint, weights), which snapshots
// still await the evaluator, and how a stopped or suspended run ends (at a checkpoint, at a
// cut, and how long it waits for the evaluator first). The learner role (learner_service.h)
// and serial mode (deploy/serial_host.h) train on what TakeNext returns, send what the core
// returns and feed it what arrives; learner_service.h states the protocol this follows.
//
// Requests: indices 1..U (U = RunProtocol::total_updates), sac.prefetch of them out at a
// time, each asked once. The outstanding ones are asked again, marked repeat (an Outbox,
// kAllAfterSilence): all at once when a new reader appeared on sample_requests (a restarted
// replay, which has none of them), else when no batch came for kRequestResend. Batches wait
// until every lower index was applied.
// Snapshots: an Outbox keyed by (env_step, final), each sent again kEvalResend after it last
// went out, until its EvalResult arrives.
// The replay: heard from with each batch and its stats (about once a second, also while it
// waits); silent for the caller's lost_after with updates still to do, it is taken for lost
// and the run cannot go on (ReplayLost).
//
// Cost: Receive, TakeNext O(log P) for P batches waiting; FinishIndex O(evaluations due);
// the Outbox calls O(n) for n messages held; the rest O(1). Not thread-safe.

#include <chrono>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "common/outbox.h"
#include "common/run_protocol.h"
#include "unthrottle/config.pb.h"
#include "unthrottle/messages.pb.h"

namespace unthrottle::learner {

class LearnerCore {
 public:
  using Clock = std::chrono::steady_clock;
  static constexpr std::chrono::seconds kEvalResend{5};
  static constexpr std::chrono::seconds kRequestResend{5};
  // A suspended learner with no update to cut after cuts where it is once no batch came for
  // this long: kCutIdle once the replay's reader is gone (stopped by the same signal), else
  // kCutIdleMax. Cutting while the replay may still serve would not be a consistent cut.
  static constexpr std::chrono::seconds kCutIdle{1};
  static constexpr std::chrono::seconds kCutIdleMax{30};
  // The longest a cut waits for the evaluator's acknowledgments (then they go into the
  // checkpoint).
  static constexpr std::chrono::seconds kCutAckWait{30};

  using SnapshotKey = std::pair<uint64_t, bool>;  // (env_step, final)

  // What the learner does after index k, in this order: request `request` (when set),
  // snapshot the current weights at each of `evaluations`, write a checkpoint when
  // `checkpoint`, publish weights version k when `weights` (unless it cuts first).
  struct AfterIndex {
    std::optional<msg::SampleRequest> request;
    std::vector<uint64_t> evaluations;
    bool checkpoint = false;
    bool weights = false;
  };

  // The protocol and sac.batch_size / prefetch / weights_every / checkpoint_every of a
  // validated configuration. `repeat_requests`: every request is marked repeat (a restored
  // learner: the replay may have served any index it asks for to the learner before it).
  LearnerCore(const config::RunConfig& config, bool repeat_requests);

  // Continues after `done` indices (a checkpoint's request_index, all counted as trained)
  // whose batches reported `env_steps`; `snapshots` (the checkpoint's unacknowledged ones)
  // are queued again. Throws std::invalid_argument when done > U.
  void Restore(uint64_t done, uint64_t env_steps, const std::vector<msg::EvalSnapshot>& snapshots);

  // The run starts at `now`: the silence before a request is asked again, and the replay's,
  // count from here.
  void Start(Clock::time_point now);
  // A fresh start's evaluations of the initial weights (version 0), in increasing order: step
  // 0 when eval.eval_at_start, and each scheduled step s <= learning_starts, since every
  // step up to learning_starts is collected before update 1 (docs/serial_mode.md). Later
  // ones come from FinishIndex. Not after Restore (the checkpoint's queue holds its own).
  std::vector<uint64_t> InitialEvaluations();
  // The first requests: done + 1 .. min(done + prefetch, U).
  std::vector<msg::SampleRequest> OpenWindow(Clock::time_point now);

  // Takes a batch that arrived at `now` (the replay is heard from). False, and counted as
  // unexpected, for an index already done, not requested, or already waiting.
  bool Receive(msg::SampleBatch batch, Clock::time_point now);
  // The batch for index done + 1 when it arrived; done becomes that index. Then the learner
  // trains on it (or rejects it) and calls FinishIndex.
  std::optional<msg::SampleBatch> TakeNext();
  // The batch for index done was trained on, or rejected (no gradient step; the index counts
  // as done all the same). Call one of them, then FinishIndex.
  void CountTrained();
  void CountRejected();
  // After index done: the batch reported `batch_env_steps`.
  AfterIndex FinishIndex(uint64_t batch_env_steps, Clock::time_point now);
  // The weights of version k are published after index k when this holds (also after 0).
  bool WeightsDue() const;

  // The requests out and unanswered to ask again at `now`, marked repeat: every one when
  // `replay_readers` (the readers matched on sample_requests) grew since the last call (a new
  // replay appeared: it has none of them), else those with no batch for kRequestResend (the
  // rule above). The first call only notes `replay_readers`.
  std::vector<msg::SampleRequest> RequestsToResend(Clock::time_point now, int replay_readers);

  // The replay's stats arrived at `now`.
  void HeardFromReplay(Clock::time_point now) { replay_heard_ = now; }
  // Why the run stops, when updates are still to do and the replay was not heard from for
  // `lost_after` (since Start, when never): its process or the network to its host is gone.
  // The message names the replay, its silence in seconds and the updates done. nullopt
  // otherwise.
  std::optional<std::string> ReplayLost(Clock::time_point now, Clock::duration lost_after) const;

  // Snapshots: QueueSnapshot replaces one of the same (env_step, final).
  void QueueSnapshot(msg::EvalSnapshot snapshot);
  bool HasQueuedSnapshots() const { return snapshots_.HasQueued(); }
  std::vector<const msg::EvalSnapshot*> TakeQueuedSnapshots(Clock::time_point now);
  // Sent ones not acknowledged kEvalResend after they last went out; counted as republished.
  std::vector<const msg::EvalSnapshot*> TakeSnapshotsToResend(Clock::time_point now);
  void Acknowledge(const msg::EvalResult& result);
  // Queued or sent, in (env_step, final) order: what a checkpoint keeps.
  std::vector<const msg::EvalSnapshot*> UnacknowledgedSnapshots() const { return snapshots_.All(); }
  size_t unacknowledged_snapshots() const { return snapshots_.size(); }

  // How a run ends before its last index. Stop: Control STOP (the learner ends where it is,
  // with a checkpoint). Suspend: Control SUSPEND or, `by_host`, the host's stop signal (the
  // run ends at a cut); the first call's `now` counts for IdleLongEnoughToCut.
  void Stop() { stopped_ = true; }
  void Suspend(Clock::time_point now, bool by_host);
  bool stopped() const { return stopped_; }
  bool suspended() const { return suspend_since_.has_value(); }
  // A suspend and no STOP: the run ends at a cut, not at a checkpoint.
  bool cut_requested() const { return suspended() && !stopped_; }
  // Whether a suspended learner cuts after the index just finished (never after the last:
  // the run completes), before it publishes that index's weights.
  bool CutsAfterIndex() const { return suspended() && done_ < protocol_.total_updates(); }
  // Whether a suspended learner waited long enough for an update to cut after (above).
  bool IdleLongEnoughToCut(Clock::time_point now, bool replay_reader_gone) const;
  // The cut starts at `now`.
  void BeginCut(Clock::time_point now) { cut_since_ = now; }
  bool cut() const { return cut_since_.has_value(); }

  // Whether the learner still waits for the evaluator's acknowledgments before it writes its
  // checkpoint and ends. At the cut: while snapshots are unacknowledged, an evaluator is
  // matched and kCutAckWait has not passed since BeginCut (the curve up to the cut is written
  // before the roles stop). After the final snapshot: while snapshots are unacknowledged and
  // an evaluator was ever seen (the launcher waits for the final result), until STOP or the
  // host's signal.
  bool AwaitsCutAcknowledgments(Clock::time_point now, bool evaluator_matched) const;
  bool AwaitsFinalAcknowledgments(bool evaluator_seen) const;

  const RunProtocol& protocol() const { return protocol_; }
  uint64_t total_updates() const { return protocol_.total_updates(); }
  uint64_t done() const { return done_; }
  bool finished() const { return done_ >= protocol_.total_updates(); }
  uint64_t env_steps() const { return env_steps_; }
  size_t pending_batches() const { return pending_.size(); }
  uint64_t unexpected_batches() const { return unexpected_; }
  // The highest index requested so far.
  uint64_t requested_through() const { return next_request_ - 1; }
  // Counts for the stats: every request handed out (resends included), resends, snapshots
  // republished, indices trained on and rejected (and rejected in a row, up to the last).
  uint64_t requests_sent() const { return requests_sent_; }
  uint64_t requests_resent() const { return requests_resent_; }
  uint64_t snapshots_republished() const { return snapshots_republished_; }
  uint64_t trained() const { return trained_; }
  uint64_t rejected() const { return rejected_; }
  uint64_t consecutive_rejections() const { return consecutive_rejections_; }
  // Puts the counts above, the progress (updates, env steps) and what is held (batches
  // waiting, snapshots unacknowledged) into `stats` under their stats keys.
  void AddStats(msg::Stats& stats) const;

 private:
  msg::SampleRequest Request(uint64_t index, bool repeat, Clock::time_point now);

  const RunProtocol protocol_;
  const uint32_t batch_size_;
  const uint64_t prefetch_;
  const uint64_t weights_every_;
  const uint64_t checkpoint_every_;  // 0: none
  const bool repeat_requests_;

  uint64_t done_ = 0;          // request indices done (k of the protocol)
  uint64_t next_request_ = 1;  // the next new index to request
  std::map<uint64_t, msg::SampleBatch> pending_;
  Outbox<uint64_t, msg::SampleRequest> requests_;
  Outbox<SnapshotKey, msg::EvalSnapshot> snapshots_;
  uint64_t env_steps_ = 0;          // of the last applied batch
  uint64_t evaluated_through_ = 0;  // env steps whose evaluations are queued
  uint64_t unexpected_ = 0;
  Clock::time_point last_batch_{};
  Clock::time_point replay_heard_{};
  std::optional<int> replay_readers_;  // at the last RequestsToResend

  bool stopped_ = false;
  bool host_stopped_ = false;
  std::optional<Clock::time_point> suspend_since_;
  std::optional<Clock::time_point> cut_since_;

  uint64_t requests_sent_ = 0;
  uint64_t requests_resent_ = 0;
  uint64_t snapshots_republished_ = 0;
  uint64_t trained_ = 0;
  uint64_t rejected_ = 0;
  uint64_t consecutive_rejections_ = 0;
};

}  // namespace unthrottle::learner
