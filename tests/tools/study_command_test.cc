// `unthrottle study toy` as a user runs it: a small study (2 seeds, a few thousand steps)
// through the real launcher produces a complete report, the CSV and the figures; a study
// interrupted and run again continues where it stopped.

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "unthrottle_cli.h"

namespace {

using namespace std::chrono_literals;
using unthrottle::study::RunUnthrottle;
using unthrottle::study::Slurp;
using unthrottle::study::StartUnthrottle;
using unthrottle::study::Unthrottle;

size_t Count(const std::string& text, const std::string& what) {
  size_t count = 0;
  for (size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++count;
  return count;
}

TEST(StudyCommand, SmallToyStudyWritesReportCurvesAndFigures) {
  const auto unthrottle = Unthrottle();
  ASSERT_TRUE(std::filesystem::exists(unthrottle)) << unthrottle;
  const auto out = std::filesystem::temp_directory_path() / ("study-" + std::to_string(getpid()));
  std::filesystem::remove_all(out);
  const std::string command = unthrottle.string() +
                              " study toy --seeds 2 --steps 2500 --eval-every 1000 --set "
                              "replay.learning_starts=500 --out " +
                              out.string() + " > " + out.string() + ".log 2>&1";
  const int status = std::system(command.c_str());
  const std::string log = Slurp(out.string() + ".log");
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << log;

  // 2 seeds x (baseline, gated, ungated), evaluations at 1000, 2000 and the final 2500.
  const std::string curves = Slurp(out / "curves.csv");
  EXPECT_EQ(
      curves.rfind("seed,arm,step,return,reach_rate,mean_abs_action,sat_frac,p95_abs_action", 0),
      0u);
  EXPECT_EQ(std::count(curves.begin(), curves.end(), '\n'), 1 + 2 * 3 * 3) << curves;
  const std::string report = Slurp(out / "report.txt");
  for (const char* expected : {"steps_to_threshold", "auc", "reached_threshold", "reach_rate",
                               "mean_abs_action", "sat_frac", "p95_abs_action", "gated", "ungated"})
    EXPECT_NE(report.find(expected), std::string::npos) << "report lacks " << expected << "\n"
                                                        << report;
  EXPECT_NE(log.find(report.substr(0, 40)), std::string::npos) << "the report is printed too";
  EXPECT_NE(log.find("wall time of the study"), std::string::npos) << log;
  for (const char* figure : {"figure_gated.png", "figure_ungated.png"}) {
    ASSERT_TRUE(std::filesystem::exists(out / figure)) << figure << "\n" << log;
    EXPECT_EQ(Slurp(out / figure).substr(1, 3), "PNG");
  }
  // Each run folder says what it did.
  EXPECT_TRUE(std::filesystem::exists(out / "runs" / "gated-s1" / "config.txtpb"));
  EXPECT_TRUE(std::filesystem::exists(out / "runs" / "gated-s1" / "run_info.txt"));
  // Each run its own TensorBoard run, so `tensorboard --logdir <study>` shows arms and seeds
  // apart.
  for (const char* run :
       {"baseline-s1", "baseline-s2", "gated-s1", "gated-s2", "ungated-s1", "ungated-s2"}) {
    const auto tb = out / "runs" / run / "tb";
    ASSERT_TRUE(std::filesystem::is_directory(tb)) << tb;
    EXPECT_EQ(std::distance(std::filesystem::directory_iterator(tb),
                            std::filesystem::directory_iterator()),
              1)
        << tb;
  }
  std::filesystem::remove_all(out);
  std::filesystem::remove(out.string() + ".log");
}

// A study cut by Ctrl-C and run again with the same command finishes what it had not, and
// computes what the same study never stopped computes (lockstep resumes bit for bit); a third
// time it runs nothing; with another budget it refuses the folder rather than mixing runs.
TEST(StudyCommand, InterruptedStudyRunAgainContinuesWhereItStopped) {
  const auto base =
      std::filesystem::temp_directory_path() / ("resumed-study-" + std::to_string(getpid()));
  std::filesystem::remove_all(base);
  std::filesystem::create_directories(base);
  const auto args = [&](const std::string& out, int steps) {
    return "study toy --seeds 1 --steps " + std::to_string(steps) +
           " --eval-every 3000 --jobs 2 --out " + (base / out).string();
  };
  const std::string study = args("cut", 12000);

  const pid_t child = StartUnthrottle(study, base / "first.log");
  ASSERT_GE(child, 0);
  // Cut once the first run has evaluated at least once.
  const auto first_curve = base / "cut" / "runs" / "baseline-s1" / "curve.csv";
  const auto deadline = std::chrono::steady_clock::now() + 120s;
  while (Count(Slurp(first_curve), "\n") < 2 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(20ms);
  kill(child, SIGINT);
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  const std::string first = Slurp(base / "first.log");
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 130) << first;
  ASSERT_FALSE(std::filesystem::exists(base / "cut" / "report.txt")) << first;
  // Two runs at a time: the third was waiting and is not started by the interrupted sweep.
  EXPECT_FALSE(std::filesystem::exists(base / "cut" / "runs" / "ungated-s1")) << first;

  // A run folder it cannot read (here a config of before env.pendulum moved) is refused with
  // the reason, and what it saved stays.
  const auto cut_run = base / "cut" / "runs" / "baseline-s1";
  const std::string config_text = Slurp(cut_run / "config.txtpb");
  std::ofstream(cut_run / "config.txtpb", std::ios::app) << "env { pendulum_g: 10 }\n";
  const auto saved = std::distance(std::filesystem::directory_iterator(cut_run / "checkpoints"),
                                   std::filesystem::directory_iterator());
  ASSERT_GT(saved, 0);
  EXPECT_NE(RunUnthrottle(study, base / "refused.log"), 0);
  EXPECT_NE(Slurp(base / "refused.log").find("env.pendulum_g is now env.pendulum.g"),
            std::string::npos)
      << Slurp(base / "refused.log");
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(cut_run / "checkpoints"),
                          std::filesystem::directory_iterator()),
            saved);
  std::ofstream(cut_run / "config.txtpb", std::ios::trunc) << config_text;

  ASSERT_EQ(RunUnthrottle(study, base / "second.log"), 0) << Slurp(base / "second.log");
  const std::string second = Slurp(base / "second.log");
  EXPECT_GE(Count(second, "over every launch: resumed"), 1u) << second;
  // Every run's wall time is recorded per launch, so the timing covers both invocations.
  const std::string info = Slurp(base / "cut" / "runs" / "baseline-s1" / "run_info.txt");
  EXPECT_EQ(Count(info, "launch_wall_s: "), 2u) << info;
  EXPECT_EQ(Count(info, " suspended\n"), 1u) << info;
  // The study's wall time is that of both invocations (the refused one ran nothing).
  EXPECT_EQ(Count(Slurp(base / "cut" / "invocations.txt"), "started "), 2u);
  EXPECT_NE(Slurp(base / "cut" / "timing.txt").find(" over 2 invocations (the last "),
            std::string::npos)
      << Slurp(base / "cut" / "timing.txt");

  ASSERT_EQ(RunUnthrottle(args("whole", 12000), base / "whole.log"), 0)
      << Slurp(base / "whole.log");
  EXPECT_EQ(Slurp(base / "cut" / "curves.csv"), Slurp(base / "whole" / "curves.csv"));

  ASSERT_EQ(RunUnthrottle(study, base / "third.log"), 0) << Slurp(base / "third.log");
  const std::string third = Slurp(base / "third.log");
  EXPECT_EQ(Count(third, "completed by an earlier invocation"), 3u) << third;
  // A line of the record that does not parse is named and left out; the report still comes.
  std::ofstream(base / "cut" / "invocations.txt", std::ios::app) << "garbage\n";
  ASSERT_EQ(RunUnthrottle(study, base / "fourth.log"), 0) << Slurp(base / "fourth.log");
  const std::string fourth = Slurp(base / "fourth.log");
  EXPECT_NE(fourth.find("invocations.txt:4: not an invocation record"), std::string::npos)
      << fourth;
  EXPECT_NE(fourth.find(" over 4 invocations (the last "), std::string::npos) << fourth;
  EXPECT_EQ(Slurp(base / "cut" / "curves.csv"), Slurp(base / "whole" / "curves.csv"));

  const std::string curves_before = Slurp(base / "cut" / "curves.csv");
  EXPECT_NE(RunUnthrottle(args("cut", 15000), base / "other.log"), 0);
  const std::string other = Slurp(base / "other.log");
  EXPECT_NE(other.find("holds a run of another configuration"), std::string::npos) << other;
  EXPECT_NE(other.find("total_steps: 12000 -> 15000"), std::string::npos) << other;
  EXPECT_EQ(Slurp(base / "cut" / "runs" / "baseline-s1" / "run_info.txt"), info)
      << "nothing of the stored run is touched";
  EXPECT_EQ(Slurp(base / "cut" / "curves.csv"), curves_before);
  std::filesystem::remove_all(base);
}

}  // namespace
