// Whole runs on a Python environment: `unthrottle run` trains on the Python double
// integrator with every role a process of its own (the actor and the evaluator each serving
// the environment from their own Python children), deterministically like any lockstep run;
// and a Python environment that fails mid-run fails the run with its own error, leaving no
// process behind.

#include <fcntl.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "common/run_config.h"
#include "common/this_binary.h"
#include "deploy/launcher.h"
#include "tests/actors/bridge_test_util.h"
#include "tests/deploy/run_test_util.h"

extern char** environ;

namespace unthrottle::actors {
namespace {

using ::testing::HasSubstr;
using unthrottle::deploy::testing::ReadFile;
using unthrottle::deploy::testing::TempDir;

// A small lockstep run on the Python double integrator, four evaluation episodes.
config::RunConfig PythonToyRun() {
  config::RunConfig config;
  config.set_seed(3);
  config.set_total_steps(600);
  *config.mutable_env() = testing::PythonDoubleIntegrator();
  config.mutable_env()->mutable_python()->set_eval_episodes(4);
  config.mutable_replay()->set_learning_starts(200);
  config.mutable_replay()->set_capacity(10000);
  config.mutable_eval()->set_eval_every(300);
  config.mutable_sac()->add_hidden(32);
  config.mutable_sac()->add_hidden(32);
  config.mutable_sac()->set_batch_size(64);
  return config;
}

// Runs `argv` with stdout and stderr into `log`; returns its wait status.
int RunCommand(const std::vector<std::string>& argv, const std::filesystem::path& log) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log.c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  std::vector<char*> args;
  for (const std::string& arg : argv) args.push_back(const_cast<char*>(arg.c_str()));
  args.push_back(nullptr);
  pid_t pid = -1;
  const int error = posix_spawn(&pid, args[0], &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (error != 0) return -1;
  int status = 0;
  waitpid(pid, &status, 0);
  return status;
}

TEST(BridgeRunTest, UnthrottleRunTrainsOnThePythonDoubleIntegratorLikeAnyLockstepRun) {
  TempDir dir("bridge-run");
  const std::filesystem::path bin = ThisBinaryDir();
  {
    std::ofstream config(dir.path() / "python_toy.txtpb");
    config << FormatRunConfig(PythonToyRun());
  }
  const int status = RunCommand(
      {(bin / "unthrottle").string(), "run", "--config", (dir.path() / "python_toy.txtpb").string(),
       "--set", "mode=\"process\"", "--run-dir", (dir.path() / "process").string()},
      dir.path() / "process.log");
  const std::string log = ReadFile(dir.path() / "process.log");
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << log;
  EXPECT_THAT(log, HasSubstr("run complete"));

  // Evaluations at 300 and 600 (the final one), four episodes each, scored -1 per step.
  const std::string curve = ReadFile(dir.path() / "process" / "curve.csv");
  std::istringstream rows(curve);
  std::string header, at_300, at_600, extra;
  std::getline(rows, header);
  std::getline(rows, at_300);
  std::getline(rows, at_600);
  EXPECT_FALSE(std::getline(rows, extra)) << curve;
  EXPECT_EQ(at_300.rfind("300,", 0), 0u) << curve;
  EXPECT_EQ(at_600.rfind("600,", 0), 0u) << curve;
  EXPECT_THAT(at_600, HasSubstr(",1,")) << "final flag: " << curve;
  const std::string resolved = ReadFile(dir.path() / "process" / "config.txtpb");
  EXPECT_THAT(resolved, HasSubstr("obs_dim: 2"));
  EXPECT_THAT(resolved, HasSubstr("python {\n    module: \"toy_double_integrator\""));

  // The same run embedded computes the same curve, bit for bit.
  deploy::LaunchOptions options;
  options.config = PythonToyRun();
  options.run_dir = dir.path() / "embedded";
  const deploy::RunOutcome outcome = deploy::LaunchRun(options);
  ASSERT_TRUE(outcome.completed);
  ASSERT_EQ(outcome.curve.size(), 2u);
  const double ret = outcome.curve.back().metrics().at("return");
  EXPECT_LE(ret, -1.0);
  EXPECT_GE(ret, -200.0);
  EXPECT_EQ(ReadFile(dir.path() / "embedded" / "curve.csv"), curve);
  EXPECT_TRUE(testing::ChildProcesses().empty());
}

TEST(BridgeRunTest, APythonEnvironmentThatRaisesFailsTheRunWithItsErrorAndLeavesNothing) {
  TempDir dir("bridge-fail");
  config::RunConfig config = PythonToyRun();
  *config.mutable_env() = testing::BridgeEnv("faulty_envs", "RaisesOnStep", R"({"at_step": 250})");
  deploy::LaunchOptions options;
  options.config = config;
  options.run_dir = dir.path() / "run";
  try {
    deploy::LaunchRun(options);
    ADD_FAILURE() << "the run did not fail";
  } catch (const std::runtime_error& error) {
    EXPECT_THAT(error.what(), HasSubstr("actor/0"));
    EXPECT_THAT(error.what(), HasSubstr("python env 'faulty_envs.RaisesOnStep'"));
    EXPECT_THAT(error.what(), HasSubstr("RuntimeError: boom at step 250"));
  }
  EXPECT_TRUE(testing::ChildProcesses().empty());
}

}  // namespace
}  // namespace unthrottle::actors
