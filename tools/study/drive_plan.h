#pragma once
// The driving study's design (docs/drive_study.md): from a warm checkpoint's summary and the
// fine-tuning arms' base configuration, which runs there are (setting x seed x arm), each
// configured how, and the study's description (drive_study.proto DriveStudySpec) that the
// report reads. Running the plan and collecting what its runs wrote is the caller's
// (tools/cli/drive_study_command.cc); nothing here starts a run.
//
// The warm stage leaves a folder with warm.txtpb (WarmCheckpoint) beside warm.ckpt; the one
// shipped with the project is data/drive_warm.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "tools/study/drive_study.pb.h"
#include "unthrottle/config.pb.h"

namespace unthrottle::study {

inline constexpr char kWarmCheckpointFile[] = "warm.ckpt";
inline constexpr char kWarmSummaryFile[] = "warm.txtpb";

// Reads <warm_dir>/warm.txtpb; a relative `path` in it (as the warm stage writes it) is taken
// relative to warm_dir, so that a warm folder can be moved or shipped. Throws
// std::runtime_error naming the file when the summary or its checkpoint is missing.
WarmCheckpoint ReadWarmSummary(const std::filesystem::path& warm_dir);

// Two lines: the checkpoint, its steps and alpha; its held-out outcome metrics.
std::string DescribeWarm(const WarmCheckpoint& warm);

// A setting named "d<density>-<entropy>" (entropy auto, off or frozen), with
// `frozen_episodes` evaluation episodes when frozen and `episodes` otherwise. Throws
// ConfigError for another name.
DriveSetting ParseDriveSetting(const std::string& name, int episodes, int frozen_episodes);

// The configuration of one fine-tuning arm (kDriveBaselineArm or kDriveBypassArm): `base`
// with the setting's density, entropy treatment and evaluation episodes, the warm start, the
// seed, the arm's bypass switch and gate and an evaluation at step 0, then `overrides`.
// Throws ConfigError for another arm or a bad override.
config::RunConfig DriveArmConfig(const config::RunConfig& base, const DriveSetting& setting,
                                 const std::string& arm, uint64_t seed,
                                 const std::filesystem::path& warm_checkpoint,
                                 const std::vector<std::string>& overrides);

// The study's defaults: the published four settings, three paired seeds.
struct DrivePlanChoices {
  std::vector<std::string> settings = {"d0.3-auto", "d0.3-off", "d0.3-frozen", "d0.1-frozen"};
  int seeds = 3;
  uint64_t first_seed = 1;
  int64_t steps = 0;       // 0: the base configuration's total_steps
  int64_t eval_every = 0;  // 0: the base configuration's eval.eval_every
  int eval_episodes = 20;
  int frozen_eval_episodes = 50;
  int last_evaluations = 10;
  std::vector<std::string> overrides;  // applied to every arm last
};

struct DriveArmRun {
  std::string setting, arm;
  uint64_t seed = 0;
  std::string label;  // "d0.3-auto bypass s1"
  config::RunConfig config;
  std::filesystem::path run_dir;  // <study_dir>/runs/<setting>-<arm>-s<seed>
};

struct DrivePlan {
  DriveStudySpec spec;
  std::vector<DriveArmRun> runs;  // per setting, per seed, baseline then bypass
};

// The runs of the study in `study_dir` from `warm` (the arms take its hidden sizes) and
// `base`. Throws ConfigError for a bad setting, arm configuration or override.
DrivePlan PlanDriveStudy(config::RunConfig base, const WarmCheckpoint& warm,
                         const DrivePlanChoices& choices, const std::filesystem::path& study_dir);

}  // namespace unthrottle::study
