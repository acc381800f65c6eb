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
// report (tools/study/drive_report.h), curves.csv, training.csv and the figures. The design
// (which runs, configured how) is tools/study/drive_plan.h; this file is flags and running it.

#include <CLI/CLI.hpp>
#include <atomic>
#include <filesystem>
#include <string>
#include <vector>

#include "tools/study/drive_plan.h"
#include "unthrottle/config.pb.h"

namespace unthrottle::tools {

using study::kWarmCheckpointFile;
using study::kWarmSummaryFile;
inline constexpr char kWarmRunFolder[] = "run";

// The checked-in defaults (tools/study/drive_warm.txtpb, drive_finetune.txtpb).
std::filesystem::path DefaultWarmConfig();
std::filesystem::path DefaultFinetuneConfig();
// The warm checkpoint shipped with the project: data/drive_warm.
std::filesystem::path ShippedWarmFolder();

struct DriveWarmOptions {
  std::string out = "studies/drive-warm";
  std::string config;  // empty: DefaultWarmConfig()
  int64_t steps = 0;   // 0: the config's total_steps
  int actors = 0;      // 0: the config's actor.num_actors
  std::vector<std::string> overrides;
  bool verbose = false;
};

struct DriveStudyOptions {
  std::string warm;    // a drive-warm folder; empty: ShippedWarmFolder()
  std::string out;     // default: studies/drive-<date>-<time>
  std::string config;  // empty: DefaultFinetuneConfig()
  study::DrivePlanChoices plan;
  int jobs = 0;  // 0: the number of cores
  bool verbose = false;
};

void AddDriveWarmOptions(CLI::App& command, DriveWarmOptions& options);
void AddDriveStudyOptions(CLI::App& command, DriveStudyOptions& options);

// Return 0 when done, 130 when interrupted (the warm run suspended: run it again), and throw
// ConfigError or std::runtime_error naming what is wrong.
int RunDriveWarmCommand(const DriveWarmOptions& options, const std::atomic<bool>& interrupt);
int RunDriveStudyCommand(DriveStudyOptions options, const std::atomic<bool>& interrupt);

}  // namespace unthrottle::tools
