// The driving study's design without running it (tools/study/drive_plan.h): which runs, how
// each arm is configured, and the warm folder's summary read from anywhere it was moved.

#include <gtest/gtest.h>

#include "common/run_config.h"
#include "study_test_dir.h"
#include "tools/study/drive_plan.h"
#include "tools/study/drive_report.h"
#include "tools/study/text_proto.h"

namespace unthrottle::study {
namespace {

WarmCheckpoint Warm() {
  WarmCheckpoint warm;
  warm.set_path("/warm/warm.ckpt");
  warm.set_log_alpha(-3.5);
  warm.add_hidden(64);
  warm.add_hidden(32);
  return warm;
}

config::RunConfig Base() {
  config::RunConfig base;
  base.set_total_steps(100000);
  base.mutable_env()->set_name("drive");
  base.mutable_env()->mutable_drive()->set_traffic_density(0.1);
  base.mutable_sac()->add_hidden(256);
  base.mutable_replay()->set_learning_starts(1000);
  base.mutable_eval()->set_eval_every(5000);
  return base;
}

TEST(DrivePlanTest, EverySettingAndSeedGetsBothArmsPairedByOneSeed) {
  DrivePlanChoices choices;
  choices.settings = {"d0.3-auto", "d0.1-frozen"};
  choices.seeds = 2;
  choices.first_seed = 4;
  choices.steps = 300;
  choices.overrides = {"sac.batch_size=32"};
  const DrivePlan plan = PlanDriveStudy(Base(), Warm(), choices, "/study");

  ASSERT_EQ(plan.runs.size(), 8u);
  EXPECT_EQ(plan.runs[0].label, "d0.3-auto baseline s4");
  EXPECT_EQ(plan.runs[1].label, "d0.3-auto bypass s4");
  EXPECT_EQ(plan.runs[7].label, "d0.1-frozen bypass s5");
  EXPECT_EQ(plan.runs[7].run_dir, "/study/runs/d0.1-frozen-bypass-s5");
  for (size_t i = 0; i < plan.runs.size(); i += 2) {
    const config::RunConfig& baseline = plan.runs[i].config;
    const config::RunConfig& bypass = plan.runs[i + 1].config;
    EXPECT_EQ(baseline.seed(), bypass.seed()) << "paired by seed";
    EXPECT_TRUE(baseline.sac().bypass_off());
    EXPECT_FALSE(bypass.sac().bypass_off());
    EXPECT_EQ(bypass.sac().a_on(), 0.9);
    for (const config::RunConfig* arm : {&baseline, &bypass}) {
      EXPECT_EQ(arm->total_steps(), 300);
      EXPECT_EQ(arm->sac().warm_start(), "/warm/warm.ckpt");
      EXPECT_EQ(std::vector<int>(arm->sac().hidden().begin(), arm->sac().hidden().end()),
                (std::vector<int>{64, 32}))
          << "the arms continue the checkpoint's networks";
      EXPECT_TRUE(arm->eval().eval_at_start());
      EXPECT_EQ(arm->sac().batch_size(), 32) << "overrides come last";
    }
  }
  const config::RunConfig& frozen = plan.runs[4].config;
  EXPECT_EQ(frozen.sac().entropy(), config::ENTROPY_FROZEN);
  EXPECT_EQ(frozen.env().drive().traffic_density(), 0.1);
  EXPECT_EQ(frozen.env().drive().eval_num_scenarios(), 50);
  EXPECT_EQ(plan.runs[0].config.env().drive().traffic_density(), 0.3);
  EXPECT_EQ(plan.runs[0].config.env().drive().eval_num_scenarios(), 20);

  EXPECT_EQ(plan.spec.budget(), 300);
  EXPECT_EQ(plan.spec.eval_every(), 5000);
  EXPECT_EQ(plan.spec.warm_up(), 1000);
  ASSERT_EQ(plan.spec.settings_size(), 2);
  EXPECT_EQ(plan.spec.warm().log_alpha(), -3.5);
}

TEST(DrivePlanTest, ABadSettingNameIsRefusedWithTheFormItShouldHave) {
  DrivePlanChoices choices;
  choices.settings = {"d0.3-hot"};
  try {
    PlanDriveStudy(Base(), Warm(), choices, "/study");
    FAIL() << "no error";
  } catch (const ConfigError& error) {
    EXPECT_NE(
        std::string(error.what()).find("\"d0.3-hot\" is not d<traffic density>-<auto|off|frozen>"),
        std::string::npos)
        << error.what();
  }
  EXPECT_THROW(ParseDriveSetting("0.3-auto", 20, 50), ConfigError);
  EXPECT_THROW(ParseDriveSetting("d-auto", 20, 50), ConfigError);
  EXPECT_THROW(ParseDriveSetting("d0.3x-auto", 20, 50), ConfigError);
}

TEST(DrivePlanTest, AWarmFolderIsReadWhereverItWasMovedAndAMissingCheckpointIsNamed) {
  TestDir dir;
  WarmCheckpoint warm = Warm();
  warm.set_path(kWarmCheckpointFile);
  std::filesystem::create_directories(dir.path() / "moved");
  WriteTextProto(dir.path() / "moved" / kWarmSummaryFile, warm);
  try {
    ReadWarmSummary(dir.path() / "moved");
    FAIL() << "no error";
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find((dir.path() / "moved" / "warm.ckpt").string()),
              std::string::npos)
        << error.what();
  }
  dir.Write("moved/warm.ckpt", "checkpoint bytes");
  EXPECT_EQ(ReadWarmSummary(dir.path() / "moved").path(),
            (dir.path() / "moved" / "warm.ckpt").string());
  EXPECT_THROW(ReadWarmSummary(dir.path() / "nowhere"), std::runtime_error);
}

}  // namespace
}  // namespace unthrottle::study
