#pragma once
// Serial mode (mode: "serial"): a lockstep run as one loop on the calling thread, without DDS
// and without another thread. The same Actor (actors/actor.h), ReplayCore, LearnerCore,
// learner backend and snapshot evaluation as the distributed roles, with the same seeds; each
// message a role would publish goes straight to the core that would take it. Per pass, in
// this order (docs/serial_mode.md states what exists at update k):
//
//   collect  Actor::Decide says step: Actor::Step with the newest policy
//   store    the actor's batches (Actor::Out) into ReplayCore::Admit, sent when the actor
//            would send them (an episode ended, actor.flush_transitions, a wait begins; not
//            on actor.flush_ms's clock: Actor::FlushClock::kOff)
//   sample   the actor waits for credit or weights: ReplayCore::ServeNext for each request
//            the rate limiter allows
//   update   LearnerCore::TakeNext, Trainer::TrainOrReject (learner/train_step.h, as the
//            learner role does), LearnerCore::FinishIndex: the next request, the evaluations
//            due (EvaluateSnapshot, appended to curve.csv), a checkpoint, the weights
//            (Actor::OnWeights: the actor's policy loads version k)
//   credit   the replay's credit for actor 0 (Actor::OnCredit)
//
// In lockstep the wire only carries these messages, in an order the protocol fixes (the
// actor cannot step before the credit or weights it waits for, the replay cannot serve k
// before step ls + k), so a serial run computes what an embedded or process run of the same
// config computes, bit for bit: curve.csv, the replay's table, sampler and limiter counts,
// and the learner's parameters (tests/deploy/serial_mode_test.cc). What differs: the
// actor's batch boundaries during warm-up (the roles also flush after actor.flush_ms, a
// clock; rows are stored in the same order either way), so the replay's batch counters.
//
// Settings: lockstep only, checked by ValidateRunConfig (one actor, ratio 1, lead 1, lag 0);
// sac.num_threads = 0 resolves to 1 (ResolveLearnerThreads), so the eigen backend starts no
// worker either. Writes the run folder as a launched run does: curve.csv, stats.jsonl (stats of
// "replay", "learner" and "actor/0" about once a second and at the end: the learner's and the
// actor's made as their roles make them, LearnerStats and Actor::TakeStats, with the same keys,
// the wire's receive counters 0 and wait_frac 0, since no batch is waited for; the replay's
// with the role's main keys), tb/, checkpoints/ (sac.checkpoint_every and the last). No replay
// snapshots, no actor state, no resume: an interrupt ends the run after the current pass with the
// learner's checkpoint (RunOutcome: neither completed nor suspended). Nothing goes on DDS,
// so `unthrottle monitor` does not see a serial run; its folder has all it would show.
//
// Cost: the distributed roles' work without the wire: per step one policy call and the
// environment step, per update the backend's update (and its copy of the batch) and a copy of
// the weights into the actor.

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>

#include "actors/actor.h"
#include "deploy/launcher.h"
#include "deploy/snapshot_evaluation.h"
#include "deploy/tensorboard/run_recorder.h"
#include "learner/backend.h"
#include "learner/checkpoint_file.h"
#include "learner/learner_core.h"
#include "learner/learner_stats.h"
#include "learner/train_step.h"
#include "replay/replay_core.h"
#include "unthrottle/config.pb.h"
#include "unthrottle/messages.pb.h"

namespace unthrottle::deploy {

class SerialRun {
 public:
  // Builds every part from `config` (resolved: ResolveRunConfig) for `run_dir` (prepared:
  // PrepareRunFolder). Throws ConfigError when config.mode is not "serial",
  // std::invalid_argument for what a role would refuse at start (unknown environment,
  // learning_starts below what the blame windows hold back, bad sac fields), CheckpointError
  // for a warm start that does not load.
  SerialRun(const config::RunConfig& config, std::filesystem::path run_dir);

  // Runs to the final evaluation, or until `interrupt` is set. `on_progress` (may be empty)
  // is called about once a second and after every evaluation. Call once. Throws
  // std::logic_error when the loop stalls (a protocol bug, never a setting: the message says
  // what waited for what) and what the parts throw (a curve that cannot be written).
  RunOutcome Run(const std::function<void(const RunProgress&)>& on_progress = {},
                 const std::atomic<bool>* interrupt = nullptr);

  // What the run holds, during (from on_progress) and after Run: for tests and debugging.
  const replay::ReplayCore& replay() const { return replay_; }
  const learner::LearnerBackend& backend() const { return trainer_.backend(); }
  const learner::LearnerCore& learner() const { return learner_; }
  uint64_t steps() const { return actor_.steps(); }

 private:
  using Clock = std::chrono::steady_clock;

  // What the actor sends: its batches into the replay, its episodes to TensorBoard.
  void Store(const actors::Actor::Out& out);
  // The replay's credit for the actor, and what the actor sends at it.
  void SendCredit();
  // The learner's weights of the updates done, to the actor (and its stats).
  void SendWeights();
  // Serves every request the replay allows and applies each batch; then the actor's credit.
  // False when nothing was served.
  bool Advance();
  void Apply(const msg::SampleBatch& batch);
  void Request(const msg::SampleRequest& request);
  void Evaluate(uint64_t env_step, bool final);
  void RecordStats(bool force);
  void Report(bool force);
  std::string Stalled() const;

  const config::RunConfig config_;
  const std::filesystem::path run_dir_;
  const Clock::time_point started_;

  actors::Actor actor_;
  replay::ReplayCore replay_;
  learner::LearnerCore learner_;
  learner::Trainer trainer_;
  learner::CheckpointWriter checkpoints_;
  learner::LearnerStats learner_stats_;

  msg::SampleBatch served_;  // reused for every served request

  CurveWriter curve_;
  std::ofstream stats_log_;
  tb::RunRecorder tensorboard_;
  RunOutcome outcome_;
  std::function<void(const RunProgress&)> on_progress_;

  Clock::time_point last_stats_;
  Clock::time_point last_report_;
};

}  // namespace unthrottle::deploy
