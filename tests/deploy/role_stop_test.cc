// A role that publishes Control STOP with a reason ends the run with that reason as its error,
// as a user sees it: `unthrottle run` in process mode, the replay's process stopped (SIGSTOP:
// silent while every other process and the machine stay up) for longer than
// dds.replay_learner_lost_after_s. The learner takes the replay for lost and stops the run
// (learner/learner_service.h); the command prints its reason and exits with status 1.

#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include "common/child_process.h"
#include "common/run_config.h"
#include "common/this_binary.h"
#include "deploy/curve_file.h"
#include "tests/deploy/run_test_util.h"

namespace unthrottle::deploy {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using testing::FindRole;
using testing::ReadFile;
using testing::SmallToyRun;
using testing::TempDir;

TEST(RoleStop, AReplaySilentForTheLostTimeEndsTheRunCommandWithTheLearnersReason) {
  TempDir dir("role-stop");
  // Far more steps than the run reaches before the replay goes silent.
  config::RunConfig config = SmallToyRun(/*seed=*/21, /*steps=*/40000, "process");
  config.mutable_dds()->set_replay_learner_lost_after_s(3);
  const fs::path config_file = dir.path() / "toy.txtpb";
  std::ofstream(config_file) << FormatRunConfig(config);
  const fs::path run_dir = dir.path() / "run";
  const fs::path log = dir.path() / "cli.log";
  ChildProcess run({(ThisBinaryDir() / "unthrottle").string(), "run", "--config",
                    config_file.string(), "--run-dir", run_dir.string()},
                   /*extra_env=*/{}, log);

  // Once the run is under way (its first evaluation is in), the replay stops for good.
  const auto deadline = Clock::now() + std::chrono::seconds(120);
  while (ReadCurve(run_dir / "curve.csv").rows.empty() && Clock::now() < deadline &&
         !run.Wait(std::chrono::milliseconds(5)))
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  const pid_t replay = FindRole(run_dir, "unthrottle-replay");
  ASSERT_GT(replay, 0) << "no replay process; " << ReadFile(log);
  ASSERT_EQ(kill(replay, SIGSTOP), 0);
  const auto stopped = Clock::now();

  // Its progress lines (stdout) are read on the way, its errors (stderr) go to the log. The
  // STOP comes about 3 s after the replay's; then the launcher gives the roles 10 s to end and
  // the stopped replay 15 s more after SIGTERM before it kills it: about 30 s in all.
  const ChildProcess::Outcome ended = run.Finish(std::chrono::seconds(90));
  const double took = std::chrono::duration<double>(Clock::now() - stopped).count();
  // The launcher kills what is left of the run on its way out; SIGKILL reaches a stopped one.
  if (FindRole(run_dir, "unthrottle-replay") == replay) kill(replay, SIGKILL);
  const std::string output = ReadFile(log);
  ASSERT_TRUE(ended.status) << "the run did not end within 90 s of the replay's stop; " << output;
  std::printf("the run ended %.1f s after the replay stopped\n", took);
  EXPECT_EQ(*ended.status, 1) << output;
  const std::string error = "error: learner: the replay was silent for ";
  const size_t at = output.find(error);
  ASSERT_NE(at, std::string::npos) << output;
  const std::string line = output.substr(at, output.find('\n', at) - at);
  EXPECT_NE(line.find(" s (no sample batch, no stats) with "), std::string::npos) << line;
  EXPECT_NE(line.find(" updates done: taken for lost (its process or the network to its host is "
                      "gone); the run stops; continue the run with `unthrottle run --resume " +
                      run_dir.string() + "`"),
            std::string::npos)
      << line;
  const std::string faults = ReadFile(run_dir / "faults.txt");
  EXPECT_NE(faults.find("learner: stopped the run: learner: the replay was silent for "),
            std::string::npos)
      << faults;
}

}  // namespace
}  // namespace unthrottle::deploy
