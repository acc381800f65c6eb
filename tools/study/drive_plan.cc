#include "tools/study/drive_plan.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "common/run_config.h"
#include "tools/study/arms.h"
#include "tools/study/drive_curves.h"
#include "tools/study/drive_report.h"
#include "tools/study/text_proto.h"

namespace unthrottle::study {

WarmCheckpoint ReadWarmSummary(const std::filesystem::path& warm_dir) {
  WarmCheckpoint warm;
  ReadTextProto(warm_dir / kWarmSummaryFile,
                "the warm checkpoint's summary (run `unthrottle study drive-warm` first)", &warm);
  const std::filesystem::path checkpoint = std::filesystem::path(warm.path()).is_absolute()
                                               ? std::filesystem::path(warm.path())
                                               : warm_dir / warm.path();
  if (warm.path().empty() || !std::filesystem::is_regular_file(checkpoint))
    throw std::runtime_error((warm_dir / kWarmSummaryFile).string() + ": its checkpoint \"" +
                             checkpoint.string() + "\" is missing");
  warm.set_path(checkpoint.lexically_normal().string());
  return warm;
}

std::string DescribeWarm(const WarmCheckpoint& warm) {
  std::ostringstream text;
  text << "warm checkpoint " << warm.path() << ": " << warm.env_steps()
       << " environment steps, alpha " << std::exp(warm.log_alpha()) << "\nheld out (density "
       << warm.traffic_density() << ", " << warm.eval_episodes() << " episodes):";
  for (int m = 0; m < kDriveOutcomeMetrics; ++m) {
    const auto found = warm.held_out().find(kDriveMetrics[m]);
    if (found != warm.held_out().end()) text << " " << kDriveMetrics[m] << " " << found->second;
  }
  return text.str() + "\n";
}

DriveSetting ParseDriveSetting(const std::string& name, int episodes, int frozen_episodes) {
  const size_t dash = name.find('-');
  const std::string entropy = dash == std::string::npos ? "" : name.substr(dash + 1);
  double density = -1;
  if (name.size() > 1 && name[0] == 'd' && dash != std::string::npos) {
    std::istringstream in(name.substr(1, dash - 1));
    in >> density;
    if (!in.eof() || in.fail()) density = -1;
  }
  if (density < 0 || (entropy != "auto" && entropy != "off" && entropy != "frozen"))
    throw ConfigError("study drive: setting \"" + name +
                      "\" is not d<traffic density>-<auto|off|frozen>, e.g. d0.3-frozen");
  DriveSetting setting;
  setting.set_name(name);
  setting.set_traffic_density(density);
  setting.set_entropy(entropy);
  setting.set_eval_episodes(entropy == "frozen" ? frozen_episodes : episodes);
  return setting;
}

config::RunConfig DriveArmConfig(const config::RunConfig& base, const DriveSetting& setting,
                                 const std::string& arm, uint64_t seed,
                                 const std::filesystem::path& warm_checkpoint,
                                 const std::vector<std::string>& overrides) {
  config::RunConfig config = base;
  config.set_seed(seed);
  config.clear_run_id();
  auto& drive = *config.mutable_env()->mutable_drive();
  drive.set_traffic_density(setting.traffic_density());
  drive.set_eval_num_scenarios(setting.eval_episodes());
  auto& sac = *config.mutable_sac();
  sac.set_warm_start(warm_checkpoint.string());
  sac.set_entropy(setting.entropy() == "off"      ? config::ENTROPY_OFF
                  : setting.entropy() == "frozen" ? config::ENTROPY_FROZEN
                                                  : config::ENTROPY_AUTO);
  if ((arm != kDriveBaselineArm && arm != kDriveBypassArm) || !ApplyArm(arm, sac))
    throw ConfigError("study drive: unknown arm \"" + arm + "\" (baseline, bypass)");
  config.mutable_eval()->set_eval_at_start(true);
  ApplyOverrides(overrides, config);
  return config;
}

DrivePlan PlanDriveStudy(config::RunConfig base, const WarmCheckpoint& warm,
                         const DrivePlanChoices& choices, const std::filesystem::path& study_dir) {
  if (choices.steps > 0) base.set_total_steps(choices.steps);
  if (choices.eval_every > 0) base.mutable_eval()->set_eval_every(choices.eval_every);
  // The arms continue the checkpoint's networks.
  *base.mutable_sac()->mutable_hidden() = warm.hidden();

  DrivePlan plan;
  plan.spec.set_last_evaluations(choices.last_evaluations);
  *plan.spec.mutable_warm() = warm;
  for (const std::string& name : choices.settings) {
    const DriveSetting setting =
        ParseDriveSetting(name, choices.eval_episodes, choices.frozen_eval_episodes);
    *plan.spec.add_settings() = setting;
    for (int k = 0; k < choices.seeds; ++k) {
      const uint64_t seed = choices.first_seed + k;
      for (const char* arm : {kDriveBaselineArm, kDriveBypassArm}) {
        DriveArmRun run;
        run.setting = name;
        run.arm = arm;
        run.seed = seed;
        run.label = name + " " + arm + " s" + std::to_string(seed);
        run.config = DriveArmConfig(base, setting, arm, seed, warm.path(), choices.overrides);
        run.run_dir = study_dir / "runs" / (name + "-" + arm + "-s" + std::to_string(seed));
        plan.runs.push_back(std::move(run));
      }
    }
  }
  if (plan.runs.empty()) throw ConfigError("study drive: no settings or no seeds, so no runs");
  const config::RunConfig& first = plan.runs.front().config;
  plan.spec.set_budget(first.total_steps());
  plan.spec.set_eval_every(first.eval().eval_every());
  plan.spec.set_warm_up(first.replay().learning_starts());
  return plan;
}

}  // namespace unthrottle::study
