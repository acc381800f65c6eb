#pragma once
// The driving study (issue 8) on the distributed system, in two commands:
//
// `unthrottle study drive-warm`: the warm checkpoint. Vanilla SAC from scratch on "drive" at
// traffic density 0.1 (tools/study/drive_warm.txtpb: [256, 256], free-running actors), in
// <out>/run. Run the same command again after an interruption and it continues the run from
// its saved state (`unthrottle run --resume`); once the run is complete it copies the final
// learner checkpoint to <out>/warm.ckpt and writes <out>/warm.txtpb (drive_study.proto
// WarmCheckpoint: its alpha and its held-out success, return, collision and out-of-road
// rates).
//
// `unthrottle study drive`: the fine-tuning arms from a warm checkpoint (by default the one
// shipped in data/drive_warm, whose README says how it was made)
// (tools/study/drive_finetune.txtpb: lockstep, one gradient step per environment step),
// baseline and gated bypass paired by seed, in each setting "d<density>-<entropy>"
// (default d0.3-auto, d0.3-off, d0.3-frozen, d0.1-frozen); evaluation at step 0 and every
// eval_every steps on the held-out block, 20 episodes (50 for the frozen settings); then the
// report (tools/study/drive_report.h), curves.csv, training.csv and the figures.

#include <CLI/CLI.hpp>
#include <atomic>
#include <filesystem>
#include <string>
#include <vector>

#include "tools/study/drive_study.pb.h"
#include "unthrottle/config.pb.h"

namespace unthrottle::tools {

inline constexpr char kWarmCheckpointFile[] = "warm.ckpt";
inline constexpr char kWarmSummaryFile[] = "warm.txtpb";
inline constexpr char kWarmRunFolder[] = "run";

// The checked-in defaults (tools/study/drive_warm.txtpb, drive_finetune.txtpb).
std::filesystem::path DefaultWarmConfig();
std::filesystem::path DefaultFinetuneConfig();
// The warm checkpoint shipped with the project: data/drive_warm.
std::filesystem::path ShippedWarmFolder();

// Reads <warm_dir>/warm.txtpb; a relative `path` in it (the shipped one's) is taken relative
// to warm_dir, so a warm folder can be moved. Throws std::runtime_error naming the file when
// the summary or its checkpoint is missing.
study::WarmCheckpoint ReadWarmSummary(const std::filesystem::path& warm_dir);

struct DriveWarmOptions {
  std::string out = "studies/drive-warm";
  std::string config;  // empty: DefaultWarmConfig()
  int64_t steps = 0;   // 0: the config's total_steps
  int actors = 0;      // 0: the config's actor.num_actors
  std::vector<std::string> overrides;
  bool verbose = false;
};

struct DriveStudyOptions {
  std::string warm;  // a drive-warm folder; empty: ShippedWarmFolder()
  std::string out;                          // default: studies/drive-<date>-<time>
  std::string config;                       // empty: DefaultFinetuneConfig()
  std::vector<std::string> settings = {"d0.3-auto", "d0.3-off", "d0.3-frozen", "d0.1-frozen"};
  int seeds = 3;
  int first_seed = 1;
  int64_t steps = 0;       // 0: the config's total_steps
  int64_t eval_every = 0;  // 0: the config's eval.eval_every
  int eval_episodes = 20;
  int frozen_eval_episodes = 50;
  int last_evaluations = 10;
  int jobs = 0;  // 0: the number of cores
  std::vector<std::string> overrides;
  bool verbose = false;
};

void AddDriveWarmOptions(CLI::App& command, DriveWarmOptions& options);
void AddDriveStudyOptions(CLI::App& command, DriveStudyOptions& options);

// Return 0 when done, 130 when interrupted (the warm run suspended: run it again), and throw
// ConfigError or std::runtime_error naming what is wrong.
int RunDriveWarmCommand(const DriveWarmOptions& options, const std::atomic<bool>& interrupt);
int RunDriveStudyCommand(DriveStudyOptions options, const std::atomic<bool>& interrupt);

// A setting named "d<density>-<entropy>" (entropy auto, off or frozen), with
// `frozen_episodes` evaluation episodes when frozen and `episodes` otherwise. Throws
// ConfigError for another name.
study::DriveSetting ParseDriveSetting(const std::string& name, int episodes, int frozen_episodes);

// The configuration of one fine-tuning arm ("baseline" or "bypass"): `base` with the
// setting's density, entropy treatment and evaluation episodes, the warm start, the seed and
// the arm's bypass switch and gate, then `overrides`.
config::RunConfig DriveArmConfig(const config::RunConfig& base, const study::DriveSetting& setting,
                                 const std::string& arm, uint64_t seed,
                                 const std::filesystem::path& warm_checkpoint,
                                 const std::vector<std::string>& overrides);

}  // namespace unthrottle::tools
