// The driving study (tools/cli/drive_study_command.h) as a user runs it, on tiny budgets:
// the warm stage interrupted and continued, the fine-tuning arms from its checkpoint, the
// report; and a lockstep run on "drive", whose blame windows hold transitions back, repeated
// bit for bit.

#include <google/protobuf/util/message_differencer.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "deploy/curve_file.h"
#include "deploy/launcher.h"
#include "learner/checkpoint_file.h"
#include "study_test_dir.h"
#include "tools/study/drive_curves.h"
#include "tools/study/drive_report.h"
#include "tools/study/text_proto.h"
#include "tools/study/training_stats.h"
#include "unthrottle_cli.h"

namespace unthrottle::study {
namespace {

using namespace std::chrono_literals;

// A warm stage small enough for a test: [32, 32], two free-running actors, episodes of at
// most 300 steps, a checkpoint every 200 updates, two held-out episodes.
std::string WarmArgs(const std::filesystem::path& out, int steps) {
  return "study drive-warm --out " + out.string() + " --steps " + std::to_string(steps) +
         " --set 'sac.hidden=[32, 32]' --set sac.batch_size=64 --set replay.learning_starts=300"
         " --set sac.checkpoint_every=200 --set env.drive.horizon=300"
         " --set env.drive.eval_num_scenarios=2 --set eval.eval_every=1000000";
}

WarmCheckpoint ReadWarm(const std::filesystem::path& warm_dir) {
  WarmCheckpoint warm;
  ReadTextProto(warm_dir / "warm.txtpb", "warm summary", &warm);
  return warm;
}

TEST(DriveWarm, InterruptedWarmStageContinuesFromItsStateAndReportsItsHeldOutMetrics) {
  TestDir dir;
  const std::filesystem::path warm = dir.path() / "warm";
  const std::filesystem::path run = warm / "run";
  // First start, interrupted (SIGINT, as Ctrl-C) once the learner has written a checkpoint.
  const pid_t child = StartUnthrottle(WarmArgs(warm, 20000), dir.path() / "first.log");
  ASSERT_GE(child, 0);
  const auto deadline = std::chrono::steady_clock::now() + 120s;
  while (!learner::NewestCheckpoint(run) && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(100ms);
  ASSERT_TRUE(learner::NewestCheckpoint(run)) << Slurp(dir.path() / "first.log");
  kill(child, SIGINT);
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  const std::string first = Slurp(dir.path() / "first.log");
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 130) << first;
  EXPECT_NE(first.find("run the same command again to continue"), std::string::npos) << first;
  EXPECT_FALSE(std::filesystem::exists(warm / "warm.txtpb"));

  // The same command again: it continues the run and summarises its checkpoint.
  ASSERT_EQ(RunUnthrottle(WarmArgs(warm, 20000), dir.path() / "second.log"), 0)
      << Slurp(dir.path() / "second.log");
  const std::string second = Slurp(dir.path() / "second.log");
  EXPECT_NE(second.find("continuing the run"), std::string::npos) << second;
  const WarmCheckpoint summary = ReadWarm(warm);
  EXPECT_EQ(summary.env_steps(), 20000);
  EXPECT_EQ(summary.traffic_density(), 0.1);
  EXPECT_EQ(summary.eval_episodes(), 2);
  EXPECT_EQ(std::vector<int>(summary.hidden().begin(), summary.hidden().end()),
            (std::vector<int>{32, 32}));
  for (const char* metric : {"return", "success_rate", "collision_rate", "out_of_road_rate"})
    EXPECT_EQ(summary.held_out().count(metric), 1u) << metric;
  EXPECT_LE(summary.held_out().at("success_rate") + summary.held_out().at("collision_rate") +
                summary.held_out().at("out_of_road_rate"),
            1.0);
  // Relative to the folder, so that a warm folder can be moved or shipped.
  EXPECT_EQ(summary.path(), "warm.ckpt");
  const ckpt::Checkpoint checkpoint = learner::ReadCheckpointFile(warm / summary.path());
  EXPECT_EQ(checkpoint.log_alpha(), summary.log_alpha());
  EXPECT_NE(checkpoint.log_alpha(), 0.0) << "auto entropy moved alpha off its start";
  // A third time there is nothing to run: it reports the same checkpoint.
  ASSERT_EQ(RunUnthrottle(WarmArgs(warm, 20000), dir.path() / "third.log"), 0);
  EXPECT_TRUE(google::protobuf::util::MessageDifferencer::Equals(ReadWarm(warm), summary));
}

TEST(DriveStudy, TinyStudyWritesACompleteReportAndItsArmsStartFromTheWarmCheckpoint) {
  TestDir dir;
  const std::filesystem::path warm = dir.path() / "warm";
  const std::filesystem::path study = dir.path() / "study";
  ASSERT_EQ(RunUnthrottle(WarmArgs(warm, 1500), dir.path() / "warm.log"), 0)
      << Slurp(dir.path() / "warm.log");
  const WarmCheckpoint summary = ReadWarm(warm);

  // Two seeds, 1000 steps per arm, evaluations at 0, 400, 800 and the final 1000 on two
  // episodes; the frozen settings' two episodes are the warm run's held-out block.
  const std::string args = "study drive --warm " + warm.string() + " --out " + study.string() +
                           " --seeds 2 --steps 1000 --eval-every 400 --eval-episodes 2"
                           " --frozen-eval-episodes 2 --last 3"
                           " --set replay.learning_starts=200 --set env.drive.horizon=300"
                           " --set sac.batch_size=64";
  ASSERT_EQ(RunUnthrottle(args, dir.path() / "study.log"), 0) << Slurp(dir.path() / "study.log");
  const std::string log = Slurp(dir.path() / "study.log");

  const std::vector<DrivePoint> curves = ReadDriveCurves(study / "curves.csv");
  EXPECT_EQ(curves.size(), 4u * 2 * 2 * 4) << "4 settings x 2 seeds x 2 arms x 4 evaluations";
  const std::string report = Slurp(study / "report.txt");
  for (const char* expected :
       {"Warm checkpoint", "Setting \"d0.3-auto\"", "Setting \"d0.3-off\"",
        "Setting \"d0.3-frozen\"", "Setting \"d0.1-frozen\"", "Last 3 evaluations", "success_rate",
        "collision_rate", "out_of_road_rate", "Paired difference series", "A ranking signal",
        "after the warm-up (step > 200)", "Blame: share of transitions", "dim 0", "dim 1",
        "Learner diagnostics", "mask_frac/1", "bypass_grad_ratio",
        "warm start: every step-0 evaluation equals the checkpoint's held-out one"})
    EXPECT_NE(report.find(expected), std::string::npos) << "report lacks " << expected << "\n"
                                                        << report;
  EXPECT_NE(log.find(report.substr(0, 40)), std::string::npos) << "the report is printed too";
  EXPECT_NE(log.find("wall time of the study"), std::string::npos) << log;
  EXPECT_TRUE(std::filesystem::exists(study / "last_evaluations.csv"));
  EXPECT_TRUE(std::filesystem::exists(study / "timing.txt"));
  if (log.find("no Python with matplotlib") == std::string::npos) {
    for (const char* figure : {"figure_d0.3-auto.png", "figure_d0.1-frozen.png"}) {
      ASSERT_TRUE(std::filesystem::exists(study / figure)) << figure << "\n" << log;
      EXPECT_EQ(Slurp(study / figure).substr(1, 3), "PNG");
    }
  }
  // The blame statistics and the bypass diagnostics come from the runs' stats.
  bool blame = false, mask = false;
  for (const TrainingValue& value : ReadTrainingValues(study / "training.csv")) {
    blame = blame || value.name == "blamed_frac/1";
    mask = mask || (value.arm == "bypass" && value.name == "mask_frac/0");
    EXPECT_FALSE(value.arm == "baseline" && value.name == "mask_frac/0");
  }
  EXPECT_TRUE(blame);
  EXPECT_TRUE(mask);
  // `unthrottle report DIR` regenerates the same report from the folder.
  std::filesystem::remove(study / "report.txt");
  RunUnthrottle("report " + study.string(), dir.path() / "report.log");
  EXPECT_EQ(Slurp(study / "report.txt"), report) << Slurp(dir.path() / "report.log");

  // Warm start: every arm's step-0 evaluation of the density-0.1 setting (the warm run's
  // block: density and episodes) is the checkpoint's own held-out evaluation.
  int compared = 0;
  for (const DrivePoint& point : curves) {
    if (point.setting != "d0.1-frozen" || point.step != 0) continue;
    ++compared;
    for (size_t m = 0; m < kDriveMetrics.size(); ++m)
      EXPECT_EQ(point.values[m], summary.held_out().at(kDriveMetrics[m]))
          << kDriveMetrics[m] << " of " << point.arm << " s" << point.seed;
  }
  EXPECT_EQ(compared, 4);
  // Frozen alpha stays at the checkpoint's value through fine-tuning; auto moves it.
  for (const char* run :
       {"d0.3-frozen-bypass-s1", "d0.1-frozen-baseline-s2", "d0.3-auto-bypass-s1"}) {
    const auto newest = learner::NewestCheckpoint(study / "runs" / run);
    ASSERT_TRUE(newest) << run;
    const double log_alpha = learner::ReadCheckpointFile(*newest).log_alpha();
    if (std::string(run).find("frozen") != std::string::npos) {
      EXPECT_EQ(log_alpha, summary.log_alpha()) << run;
    } else {
      EXPECT_NE(log_alpha, summary.log_alpha()) << run;
    }
  }
}

// The shipped warm checkpoint (data/drive_warm) is what `study drive` starts from when no
// --warm is given; it loads, and each arm's step-0 evaluation (deterministic, the 50 held-out
// scenarios at density 0.1, through the real evaluator) reproduces exactly the held-out
// numbers stored beside it, which the warm run's own evaluator wrote during training.
TEST(DriveStudy, StartsFromTheShippedWarmCheckpointAndReproducesItsStoredHeldOutEvaluation) {
  TestDir dir;
  const std::filesystem::path shipped = UNTHROTTLE_SHIPPED_WARM_DIR;
  const WarmCheckpoint summary = ReadWarm(shipped);
  const ckpt::Checkpoint checkpoint = learner::ReadCheckpointFile(shipped / summary.path());
  EXPECT_EQ(checkpoint.log_alpha(), summary.log_alpha());
  EXPECT_EQ(static_cast<int64_t>(checkpoint.env_steps()), summary.env_steps());
  ASSERT_EQ(summary.eval_episodes(), 50);

  const std::filesystem::path study = dir.path() / "study";
  ASSERT_EQ(RunUnthrottle("study drive --out " + study.string() +
                              " --settings d0.1-frozen --seeds 1 --steps 200 --eval-every 200"
                              " --set replay.learning_starts=100",
                          dir.path() / "study.log"),
            0)
      << Slurp(dir.path() / "study.log");
  const std::string log = Slurp(dir.path() / "study.log");
  EXPECT_NE(log.find("warm checkpoint " + (shipped / "warm.ckpt").lexically_normal().string()),
            std::string::npos)
      << "says which checkpoint it started from\n"
      << log;
  for (const char* run : {"d0.1-frozen-baseline-s1", "d0.1-frozen-bypass-s1"}) {
    const Curve curve = deploy::ReadCurve(study / "runs" / run / "curve.csv");
    ASSERT_FALSE(curve.rows.empty()) << run;
    const msg::EvalResult& start = curve.rows.front();
    ASSERT_EQ(start.env_step(), 0u) << run;
    for (size_t m = 0; m < kDriveMetrics.size(); ++m)
      EXPECT_EQ(start.metrics().at(kDriveMetrics[m]), summary.held_out().at(kDriveMetrics[m]))
          << kDriveMetrics[m] << " of " << run;
  }
}

// A lockstep run on "drive": its blame windows hold up to 100 transitions of every running
// episode back (episodes end at the 300-step horizon at the earliest), and the run still
// completes with every transition stored, bit for bit the same twice.
TEST(DriveLockstep, RunWithHeldBackTransitionsCompletesAndRepeatsBitForBit) {
  TestDir dir;
  config::RunConfig config;
  config.set_seed(5);
  config.set_total_steps(700);
  config.mutable_env()->set_name("drive");
  config.mutable_env()->mutable_drive()->set_eval_num_scenarios(2);
  config.mutable_env()->mutable_drive()->set_horizon(300);
  config.mutable_replay()->set_learning_starts(150);
  config.mutable_eval()->set_eval_every(200);
  config.mutable_sac()->add_hidden(32);
  config.mutable_sac()->add_hidden(32);
  config.mutable_sac()->set_batch_size(64);
  config.mutable_sac()->set_bypass_off(false);
  std::vector<std::string> curves;
  for (int repetition = 0; repetition < 2; ++repetition) {
    deploy::LaunchOptions options;
    options.config = config;
    options.run_dir = dir.path() / ("run" + std::to_string(repetition));
    const deploy::RunOutcome outcome = deploy::LaunchRun(options);
    ASSERT_TRUE(outcome.completed);
    const auto& replay = outcome.final_stats.at("replay").values();
    EXPECT_EQ(replay.at("inserted_total"), 700) << "every transition stored once";
    EXPECT_EQ(replay.at("collected_total"), 700);
    EXPECT_GT(outcome.final_stats.at("actor/0").values().at("episodes"), 0);
    curves.push_back(Slurp(options.run_dir / "curve.csv"));
  }
  EXPECT_EQ(std::count(curves[0].begin(), curves[0].end(), '\n'), 1 + 4) << curves[0];
  EXPECT_EQ(curves[0], curves[1]);
}

}  // namespace
}  // namespace unthrottle::study
