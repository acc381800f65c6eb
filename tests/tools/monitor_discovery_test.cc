// Finding runs from their folders, and the monitor's verdict on runs it cannot see.

#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>
#include <sstream>

#include "common/run_config.h"
#include "tests/deploy/run_test_util.h"
#include "tools/monitor/curve_file.h"
#include "tools/monitor/monitor.h"
#include "tools/monitor/run_discovery.h"

namespace unthrottle::monitor {
namespace {

namespace fs = std::filesystem;
using deploy::testing::TempDir;

void WriteRunFolder(const fs::path& dir, const std::string& run_id, int64_t total_steps = 0) {
  fs::create_directories(dir);
  std::ofstream(dir / "run_info.txt")
      << "run_id: " << run_id << "\nseed: 1\nstarted: 2026-12-13T07:00:00+0000\n"
      << "resumed: 2026-12-13T09:28:55+0100\n";
  if (total_steps > 0) {
    config::RunConfig config;
    config.set_run_id(run_id);
    config.set_total_steps(total_steps);
    std::ofstream(dir / "config.txtpb") << FormatRunConfig(config);
  }
}

void Age(const fs::path& dir, std::chrono::hours by) {
  for (const auto& entry : fs::recursive_directory_iterator(dir))
    fs::last_write_time(entry.path(), fs::file_time_type::clock::now() - by);
}

TEST(RunDiscovery, FindsRunFoldersOfRunsAndStudiesButNothingInsideARunFolder) {
  TempDir root("monitor-discovery");
  WriteRunFolder(root.path() / "runs" / "a", "run-a", /*total_steps=*/5000);
  WriteRunFolder(root.path() / "studies" / "toy" / "runs" / "baseline-s1", "run-b");
  WriteRunFolder(root.path() / "runs" / "a" / "checkpoints" / "x", "inside-a-run");
  WriteRunFolder(root.path() / ".hidden" / "c", "hidden");
  WriteRunFolder(root.path() / "one" / "two" / "three" / "four" / "five", "too-deep");
  fs::create_directories(root.path() / "runs" / "broken");
  std::ofstream(root.path() / "runs" / "broken" / "run_info.txt") << "seed: 1\n";

  const std::vector<RunFolder> found = FindRunFolders(root.path());
  ASSERT_EQ(found.size(), 2u);
  EXPECT_EQ(found[0].run_id, "run-a");
  ASSERT_TRUE(found[0].config);
  EXPECT_EQ(found[0].config->total_steps(), 5000);
  EXPECT_EQ(found[0].started, std::chrono::system_clock::from_time_t(1797150535));  // 08:28:55Z
  EXPECT_EQ(found[1].run_id, "run-b");
  EXPECT_FALSE(found[1].config);
  EXPECT_LT(found[0].idle_s, 60);
  EXPECT_TRUE(FindRunFolders(root.path() / "no-such-folder").empty());
}

TEST(RunDiscovery, FolderWithoutRunIdIsAnErrorNamingItsFile) {
  TempDir root("monitor-discovery");
  fs::create_directories(root.path() / "r");
  std::ofstream(root.path() / "r" / "run_info.txt") << "seed: 1\n";
  try {
    ReadRunFolder(root.path() / "r");
    ADD_FAILURE() << "a run_info.txt without run id was accepted";
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find("r/run_info.txt"), std::string::npos) << error.what();
  }
}

TEST(RunDiscovery, IdleTimeFollowsTheNewestFileARunWrites) {
  TempDir root("monitor-discovery");
  const fs::path run = root.path() / "run";
  WriteRunFolder(run, "run-idle");
  fs::create_directories(run / "logs");
  std::ofstream(run / "logs" / "actor-0.log") << "x\n";
  Age(run, std::chrono::hours(2));
  EXPECT_GT(ReadRunFolder(run).idle_s, 3600);
  std::ofstream(run / "stats.jsonl") << "{}\n";
  EXPECT_LT(ReadRunFolder(run).idle_s, 60);
}

TEST(CurveFile, ReadsTheEvaluatorsRowsAndSkipsAHalfWrittenOne) {
  TempDir root("monitor-curve");
  EXPECT_TRUE(ReadCurveFile(root.path()).empty());
  std::ofstream(root.path() / "curve.csv") << "step,update,final,reach_rate,return\n"
                                           << "0,0,0,0.25,-190.5\n"
                                           << "2000,850,1,,-120\n"
                                           << "4000,18";
  const std::vector<msg::EvalResult> curve = ReadCurveFile(root.path());
  ASSERT_EQ(curve.size(), 2u);
  EXPECT_EQ(curve[0].env_step(), 0u);
  EXPECT_EQ(curve[0].metrics().at("reach_rate"), 0.25);
  EXPECT_EQ(curve[1].env_step(), 2000u);
  EXPECT_EQ(curve[1].update(), 850u);
  EXPECT_TRUE(curve[1].final());
  EXPECT_EQ(curve[1].metrics().at("return"), -120);
  EXPECT_FALSE(curve[1].metrics().count("reach_rate"));
}

TEST(Monitor, JoiningARunShowsTheCurveItsFolderHoldsWithoutCallingItAlive) {
  TempDir root("monitor-curve");
  const fs::path run = root.path() / "run";
  WriteRunFolder(run, "monitor-curve-" + std::to_string(getpid()), /*total_steps=*/4000);
  std::ofstream(run / "curve.csv") << "step,update,final,return\n0,0,0,-190\n2000,1700,0,-150\n";
  MonitorOptions options;
  options.run_dirs = {run.string()};
  const Clock::time_point now = Clock::now();
  Monitor monitor(options, now);
  std::ostringstream warnings;
  monitor.Refresh(now, warnings);
  const RunSnapshot snapshot = monitor.Snapshots(now)[0];
  ASSERT_EQ(snapshot.curve.size(), 2u);
  EXPECT_EQ(snapshot.curve[1].value, -150);
  EXPECT_EQ(snapshot.last_message_s, -1);
  EXPECT_FALSE(snapshot.finished);
}

TEST(Monitor, AllJoinsTheActiveRunsOnly) {
  TempDir root("monitor-all");
  const std::string tag = std::to_string(getpid());
  WriteRunFolder(root.path() / "runs" / "live", "monitor-all-live-" + tag, /*total_steps=*/100);
  WriteRunFolder(root.path() / "runs" / "old", "monitor-all-old-" + tag, /*total_steps=*/100);
  Age(root.path() / "runs" / "old", std::chrono::hours(2));
  MonitorOptions options;
  options.all = true;
  options.runs_dirs = {root.path().string()};
  options.active_within_s = 600;
  const Clock::time_point now = Clock::now();
  Monitor monitor(options, now);
  std::ostringstream warnings;
  monitor.Refresh(now, warnings);
  const std::vector<RunSnapshot> runs = monitor.Snapshots(now);
  ASSERT_EQ(runs.size(), 1u) << warnings.str();
  EXPECT_EQ(runs[0].run_id, "monitor-all-live-" + tag);
  EXPECT_TRUE(runs[0].config_known);
  EXPECT_EQ(runs[0].folder, (root.path() / "runs" / "live").string());
}

TEST(Monitor, OnceOnARunNobodyRunsReportsEveryRoleMissingAndFails) {
  MonitorOptions options;
  options.run_ids = {"monitor-nobody-" + std::to_string(getpid())};
  options.runs_dirs = {};
  options.once = true;
  options.wait_s = 1;
  options.lost_after_s = 0.5;  // never heard from for longer: missing, not waiting
  std::ostringstream out;
  const std::atomic<bool> never{false};
  EXPECT_EQ(RunMonitor(options, out, /*terminal=*/false, never), kMonitorUnhealthy);
  for (const char* row : {"replay     missing", "learner    missing", "evaluator  missing",
                          "actor/0    missing", "waiting for the run"})
    EXPECT_NE(out.str().find(row), std::string::npos) << row << " in\n" << out.str();
}

TEST(Monitor, NamesNoRunIsAnError) {
  EXPECT_THROW(Monitor(MonitorOptions(), Clock::now()), std::invalid_argument);
}

}  // namespace
}  // namespace unthrottle::monitor
