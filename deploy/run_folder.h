#pragma once
// A run's folder: what it did (config as used, seed, versions) beside its results.
//
//   <run_dir>/config.txtpb       the resolved configuration, every default filled in
//   <run_dir>/run_info.txt       run id, seed, mode, host, start time, versions; each resume
//   <run_dir>/curve.csv          written by the evaluator (deploy/curve_file.h)
//   <run_dir>/stats.jsonl        every role's stats as the launcher received them
//   <run_dir>/faults.txt         what failed during the run and what the launcher did about it
//   <run_dir>/checkpoints/       learner-<k>.ckpt, written by the learner
//   <run_dir>/replay_snapshots/  snapshot-<n>/ with its COMPLETE marker (replay/snapshot.h)
//   <run_dir>/actor_state/       actor-<i>.state (actors/actor_state_file.h)
//   <run_dir>/logs/              one log per role in process mode
//   <run_dir>/tb/                TensorBoard event files (deploy/tensorboard/run_recorder.h)
//
// Resume state. A run is cut (Control SUSPEND, a signal) at one protocol point: the learner
// finishes update k, writes learner-k.ckpt (networks, optimisers, log_alpha, update count,
// generator, the indices done, snapshots not yet evaluated) and publishes Control CUT{k}
// before weights version k; then the replay snapshots (table, sampler, limiter counters,
// pending requests: k served), each actor saves its state (environments mid-episode, random
// streams, episode counters, steps, the policy it acts with, batches not yet acknowledged),
// and the curve holds every evaluation so far. Each is written so that a half-written one is
// never read: checkpoints and actor states by writing aside and renaming, snapshots by their
// marker. `unthrottle run --resume <run_dir>` starts every role from the newest of its
// state; in lockstep they agree and the resumed run is bit-identical to one never stopped.
// State that does not agree (a run killed, not cut) is reconciled, not bit-identically: the
// replay serves again what a learner from an older checkpoint asks for, counts as served
// what a newer one did, and actors send again or re-collect what the replay lacks.

#include <filesystem>
#include <optional>
#include <string>

#include "unthrottle/config.pb.h"
#include "unthrottle/messages.pb.h"

namespace unthrottle::deploy {

// Fills in what the roles need but a user does not write: a run id when empty, and the
// environment's spaces (env.obs_dim / env.act_dim). Throws ConfigError on inconsistency.
config::RunConfig ResolveRunConfig(config::RunConfig config);

// A fresh run id: "<env>-s<seed>-<yyyymmdd-hhmmss>-<pid>-<counter>".
std::string NewRunId(const config::RunConfig& config);

// Creates the folder and writes config.txtpb and run_info.txt. What an earlier run left in
// the folder (curve, stats, faults, logs, checkpoints, snapshots, actor states) is removed
// first, so that no role of this run restores another run's state. Throws
// std::runtime_error naming the path when it cannot.
// `learner_threads` says in run_info.txt how sac.num_threads was chosen (see
// ResolveLearnerThreads); empty for nothing.
void PrepareRunFolder(const config::RunConfig& resolved, const std::filesystem::path& run_dir,
                      const std::string& learner_threads = "");

// The configuration of the run in `run_dir` for --resume: <run_dir>/config.txtpb, which must
// parse and validate, with its run id and spaces; the folder must hold a learner checkpoint
// or a replay snapshot of that run, and its curve must not have the final evaluation yet.
// Throws ConfigError (config) or std::runtime_error (state) naming what is wrong.
config::RunConfig LoadRunForResume(const std::filesystem::path& run_dir);

// Whether the folder holds saved state of a run: a learner checkpoint or a complete replay
// snapshot. Such a folder is resumed or refused, never prepared afresh (which would remove it).
bool HoldsSavedState(const std::filesystem::path& run_dir);

// The final evaluation on <run_dir>/curve.csv, or nullopt when the run there has not finished
// (or there is none).
std::optional<msg::EvalResult> FinalEvaluation(const std::filesystem::path& run_dir);

// The resume state in the folder, one line: the newest learner checkpoint, the newest
// complete replay snapshot, each actor's saved state, the curve's rows.
std::string DescribeResumeState(const config::RunConfig& config,
                                const std::filesystem::path& run_dir);

// Appends "resumed: <time>" to run_info.txt.
void NoteResume(const std::filesystem::path& run_dir);

// Appends "launch_wall_s: <seconds> <how>" to run_info.txt when a launch of the run ends
// (`how`: completed, suspended); a run resumed n times has n + 1 such lines.
void NoteLaunchEnd(const std::filesystem::path& run_dir, double wall_s, const std::string& how);

// The sum of the run's launch_wall_s lines: its wall time over every launch that ended.
double RecordedWallSeconds(const std::filesystem::path& run_dir);

// Versions of the project and its dependencies, one "name: version" per line.
std::string VersionReport();

}  // namespace unthrottle::deploy
