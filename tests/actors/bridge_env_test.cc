// The Python bridge (PythonEnv over bridge_server.py) against the environments of
// tests/actors/bridge_envs/: the Python port of the toy follows the native one, the spaces
// and actions are mapped as documented, and every way a Python environment can break is
// reported by name with the child stopped and reaped.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "actors/envs/pendulum/pendulum.h"
#include "actors/envs/python/python_env.h"
#include "actors/envs/toy/double_integrator.h"
#include "actors/evaluation.h"
#include "common/run_config.h"
#include "tests/actors/bridge_test_util.h"

namespace unthrottle::actors {
namespace {

using testing::BridgeEnv;
using testing::ChildProcesses;
using ::testing::HasSubstr;
using testing::PythonDoubleIntegrator;

// Steps both environments with the same actions to the end of the episode, expecting the
// same observations, rewards, scores and ends. The native toy may fuse multiply-adds
// (-march=native), Python cannot: they agree to rounding, not bit for bit.
void ExpectSameEpisode(Env& native, Env& python, const float* native_obs, const float* python_obs,
                       double phase) {
  float obs_n[2] = {native_obs[0], native_obs[1]}, obs_p[2] = {python_obs[0], python_obs[1]};
  ASSERT_FLOAT_EQ(obs_n[0], obs_p[0]);
  ASSERT_FLOAT_EQ(obs_n[1], obs_p[1]);
  for (int step = 0;; ++step) {
    SCOPED_TRACE("step " + std::to_string(step));
    // Beyond [-1, 1] at times, so that clipping is compared too.
    const float action = static_cast<float>(1.3 * std::sin(0.37 * step + phase));
    const StepResult n = native.Step(&action, obs_n);
    const StepResult p = python.Step(&action, obs_p);
    ASSERT_NEAR(obs_p[0], obs_n[0], 1e-6);
    ASSERT_NEAR(obs_p[1], obs_n[1], 1e-6);
    ASSERT_NEAR(p.reward, n.reward, 1e-5);
    ASSERT_EQ(p.score, n.score);
    ASSERT_EQ(p.terminated, n.terminated);
    ASSERT_EQ(p.truncated, n.truncated);
    ASSERT_EQ(p.failure, msg::FAILURE_NONE);
    if (n.terminated || n.truncated) return;
  }
}

TEST(BridgeEnvTest, PythonDoubleIntegratorFollowsTheNativeOneFromTheSameSeed) {
  DoubleIntegrator native{config::EnvConfig()};
  PythonEnv python{PythonDoubleIntegrator()};
  for (uint64_t seed : {1u, 2u, 977u}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    float obs_n[2], obs_p[2];
    native.Reset(seed, obs_n);
    python.Reset(seed, obs_p);
    ExpectSameEpisode(native, python, obs_n, obs_p, static_cast<double>(seed));
  }
}

TEST(BridgeEnvTest, PythonDoubleIntegratorHasTheNativeEvaluationGrid) {
  DoubleIntegrator native{config::EnvConfig()};
  PythonEnv python{PythonDoubleIntegrator()};
  ASSERT_EQ(python.EvaluationEpisodes(), 44);
  for (int index : {0, 1, 21, 22, 43}) {
    SCOPED_TRACE("evaluation episode " + std::to_string(index));
    float obs_n[2], obs_p[2];
    native.ResetEvaluation(index, obs_n);
    python.ResetEvaluation(index, obs_p);
    ExpectSameEpisode(native, python, obs_n, obs_p, 0.5 * index);
  }
}

// The native toy with its evaluation set cut to the first `episodes` grid starts, as
// python.eval_episodes cuts the Python one's.
class FirstEvaluationEpisodes : public DoubleIntegrator {
 public:
  explicit FirstEvaluationEpisodes(int episodes)
      : DoubleIntegrator(config::EnvConfig()), episodes_(episodes) {}
  int EvaluationEpisodes() const override { return episodes_; }

 private:
  int episodes_;
};

TEST(BridgeEnvTest, EvaluatesLikeTheNativeDoubleIntegrator) {
  // Eight episodes: the evaluator starts a process per episode. A smooth controller, so
  // that rounding differences cannot flip an action.
  const BatchPolicy controller = [](const float* obs, int n, float* action) {
    for (int i = 0; i < n; ++i) action[i] = -1.5f * obs[2 * i] - 2.0f * obs[2 * i + 1];
  };
  config::EnvConfig python_config = PythonDoubleIntegrator();
  python_config.mutable_python()->set_eval_episodes(8);
  const auto native =
      Evaluate([] { return std::make_unique<FirstEvaluationEpisodes>(8); }, controller);
  const auto python = Evaluate([&] { return MakeEnv(python_config); }, controller);
  ASSERT_EQ(python.size(), native.size());
  for (const auto& [name, value] : native) EXPECT_NEAR(python.at(name), value, 1e-6) << name;
  EXPECT_GT(native.at("reach_rate"), 0.5);
  EXPECT_TRUE(ChildProcesses().empty());
}

TEST(BridgeEnvTest, NativePendulumFollowsGymnasiumsFormulasInNumpy) {
  // gymnasium_pendulum.py steps with Gymnasium's numpy expressions (float32 action array,
  // float64 state); it starts where the native Pendulum does for the same seed.
  config::EnvConfig python_config = BridgeEnv("gymnasium_pendulum", "Pendulum", R"({"g": 9.81})");
  config::EnvConfig native_config;
  native_config.mutable_pendulum()->set_g(9.81);
  PythonEnv python{python_config};
  Pendulum native{native_config};
  ASSERT_EQ(python.spec().obs_dim, 3);
  ASSERT_EQ(python.spec().max_episode_steps, 200);
  for (uint64_t seed : {0u, 5u, 123u}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    float obs_n[3], obs_p[3];
    native.Reset(seed, obs_n);
    python.Reset(seed, obs_p);
    for (int step = 0;; ++step) {
      SCOPED_TRACE("step " + std::to_string(step));
      for (int i = 0; i < 3; ++i) ASSERT_NEAR(obs_p[i], obs_n[i], 1e-5);
      // Beyond [-1, 1] at times, so that the torque clipping is compared too.
      const float action = static_cast<float>(1.2 * std::sin(0.21 * step + seed));
      const StepResult n = native.Step(&action, obs_n);
      const StepResult p = python.Step(&action, obs_p);
      ASSERT_NEAR(p.score, n.score, 1e-4 * (1 + std::abs(n.score)));
      ASSERT_EQ(p.terminated, n.terminated);
      ASSERT_EQ(p.truncated, n.truncated);
      if (n.truncated) break;
    }
  }
}

TEST(BridgeEnvTest, ReportsSpacesAndStepLimitsOfTheObject) {
  PythonEnv env{PythonDoubleIntegrator()};
  EXPECT_EQ(env.spec().name, "python:toy_double_integrator.DoubleIntegrator");
  EXPECT_EQ(env.spec().obs_dim, 2);
  EXPECT_EQ(env.spec().act_dim, 1);
  EXPECT_EQ(env.spec().max_episode_steps, 200);
  EXPECT_FALSE(env.spec().has_failures);

  config::EnvConfig shorter = PythonDoubleIntegrator();
  shorter.set_max_episode_steps(3);
  shorter.mutable_python()->set_eval_episodes(4);
  PythonEnv limited{shorter};
  EXPECT_EQ(limited.spec().max_episode_steps, 3);
  EXPECT_EQ(limited.EvaluationEpisodes(), 4);
  float obs[2];
  limited.Reset(5, obs);
  const float action = 0;
  EXPECT_FALSE(limited.Step(&action, obs).truncated);
  EXPECT_FALSE(limited.Step(&action, obs).truncated);
  EXPECT_TRUE(limited.Step(&action, obs).truncated);
  EXPECT_THROW(limited.Step(&action, obs), std::logic_error);
  EXPECT_THROW(limited.ResetEvaluation(4, obs), std::out_of_range);
}

TEST(BridgeEnvTest, ObjectWithoutAnEvaluationSetGetsTenSeededEpisodes) {
  PythonEnv env{BridgeEnv("faulty_envs", "Counter")};
  EXPECT_EQ(env.EvaluationEpisodes(), PythonEnv::kDefaultEvaluationEpisodes);
  // Counter observes its episode's seed (modulo 1000) as obs[1].
  float obs[3];
  env.ResetEvaluation(9, obs);
  EXPECT_EQ(obs[1], 9.0f);
  env.Reset(1234, obs);
  EXPECT_EQ(obs[1], 234.0f);
}

TEST(BridgeEnvTest, RejectsMoreEvaluationEpisodesThanTheObjectHas) {
  config::EnvConfig config = PythonDoubleIntegrator();
  config.mutable_python()->set_eval_episodes(45);
  EXPECT_THROW(PythonEnv{config}, std::invalid_argument);
  EXPECT_TRUE(ChildProcesses().empty());
}

TEST(BridgeEnvTest, MapsActionsFromMinusOneOneOntoTheBox) {
  // EchoAction observes its action; its box is [-2, 2] x [0, 10].
  PythonEnv env{BridgeEnv("faulty_envs", "EchoAction")};
  ASSERT_EQ(env.spec().act_dim, 2);
  float obs[2];
  env.Reset(0, obs);
  const float actions[][2] = {{-1, -1}, {1, 1}, {0, 0}, {0.5f, -0.5f}, {3, -7}};
  const float expected[][2] = {{-2, 0}, {2, 10}, {0, 5}, {1, 2.5f}, {2, 0}};
  for (int i = 0; i < 5; ++i) {
    env.Step(actions[i], obs);
    EXPECT_FLOAT_EQ(obs[0], expected[i][0]) << "action " << i;
    EXPECT_FLOAT_EQ(obs[1], expected[i][1]) << "action " << i;
  }
}

TEST(BridgeEnvTest, MapsConfiguredInfoKeysToFailures) {
  const float action = 0;
  float obs[3];
  const auto ending = [&](const config::EnvConfig& config) {
    PythonEnv env{config};
    env.Reset(0, obs);
    env.Step(&action, obs);
    EXPECT_EQ(env.Step(&action, obs).failure, msg::FAILURE_NONE);  // flags false mid-episode
    const StepResult last = env.Step(&action, obs);
    EXPECT_TRUE(last.terminated);
    return std::make_pair(env.spec().has_failures, last.failure);
  };
  const auto metadrive_keys = [](config::EnvConfig config) {
    config.mutable_python()->add_crash_info_keys("crash_vehicle");
    config.mutable_python()->add_crash_info_keys("crash_object");
    config.mutable_python()->add_out_of_road_info_keys("out_of_road");
    return config;
  };
  EXPECT_EQ(ending(metadrive_keys(
                BridgeEnv("faulty_envs", "FailsAtTheEnd", R"({"crash_object": true})"))),
            std::make_pair(true, msg::FAILURE_CRASH));
  EXPECT_EQ(
      ending(metadrive_keys(BridgeEnv("faulty_envs", "FailsAtTheEnd", R"({"out_of_road": 1})"))),
      std::make_pair(true, msg::FAILURE_OUT_OF_ROAD));
  EXPECT_EQ(ending(metadrive_keys(BridgeEnv("faulty_envs", "FailsAtTheEnd",
                                            R"({"out_of_road": true, "crash_vehicle": true})"))),
            std::make_pair(true, msg::FAILURE_CRASH));
  EXPECT_EQ(
      ending(metadrive_keys(BridgeEnv("faulty_envs", "FailsAtTheEnd", R"({"arrive_dest": true})"))),
      std::make_pair(true, msg::FAILURE_NONE));
  // Without failure keys nothing is a failure.
  EXPECT_EQ(ending(BridgeEnv("faulty_envs", "FailsAtTheEnd", R"({"crash_vehicle": true})")),
            std::make_pair(false, msg::FAILURE_NONE));
}

TEST(BridgeEnvTest, OutputOnStdoutDoesNotDisturbTheProtocol) {
  PythonEnv env{BridgeEnv("faulty_envs", "Noisy")};
  float obs[3];
  env.Reset(0, obs);
  const float action = 0;
  for (int step = 1; step <= 5; ++step) {
    env.Step(&action, obs);
    EXPECT_EQ(obs[0], static_cast<float>(step));
  }
}

TEST(BridgeEnvTest, LeavesNoChildProcessBehind) {
  {
    PythonEnv a{PythonDoubleIntegrator()}, b{BridgeEnv("faulty_envs", "Counter")};
    EXPECT_EQ(ChildProcesses().size(), 2u);
  }
  EXPECT_TRUE(ChildProcesses().empty());
}

// Expects `run` to throw PythonEnvError with each of `parts` in its message, and no child
// process left afterwards.
template <class Run>
void ExpectReported(Run run, const std::vector<std::string>& parts) {
  try {
    run();
    ADD_FAILURE() << "no PythonEnvError";
  } catch (const PythonEnvError& error) {
    for (const std::string& part : parts) EXPECT_THAT(error.what(), HasSubstr(part));
  }
  EXPECT_TRUE(ChildProcesses().empty());
}

TEST(BridgeEnvTest, ReportsAModuleThatCannotBeImported) {
  ExpectReported([] { PythonEnv env{BridgeEnv("no_such_module", "Env")}; },
                 {"python env 'no_such_module.Env'", "open failed",
                  "ModuleNotFoundError: No module named 'no_such_module'"});
  ExpectReported([] { PythonEnv env{BridgeEnv("broken_import", "Env")}; },
                 {"python env 'broken_import.Env'", "open failed",
                  "No module named 'a_dependency_that_is_not_installed'", "broken_import.py"});
}

TEST(BridgeEnvTest, ReportsAMissingClass) {
  ExpectReported([] { PythonEnv env{BridgeEnv("faulty_envs", "NoSuchClass")}; },
                 {"python env 'faulty_envs.NoSuchClass'", "has no 'NoSuchClass'"});
}

TEST(BridgeEnvTest, ReportsAnExceptionInStepWithItsTraceback) {
  PythonEnv env{BridgeEnv("faulty_envs", "RaisesOnStep", R"({"at_step": 3})")};
  float obs[3];
  env.Reset(0, obs);
  const float action = 0;
  env.Step(&action, obs);
  env.Step(&action, obs);
  ExpectReported([&] { env.Step(&action, obs); },
                 {"python env 'faulty_envs.RaisesOnStep'", "step failed",
                  "RuntimeError: boom at step 3", "Traceback", "faulty_envs.py"});
  // Broken for good: later calls say so instead of talking to a dead process.
  EXPECT_THROW(env.Reset(0, obs), PythonEnvError);
}

TEST(BridgeEnvTest, ReportsAnswersOfTheWrongShape) {
  const float action = 0;
  float obs[3];
  ExpectReported(
      [&] {
        PythonEnv env{BridgeEnv("faulty_envs", "WrongObservationSize")};
        env.Reset(0, obs);
        env.Step(&action, obs);
      },
      {"python env 'faulty_envs.WrongObservationSize'",
       "step returned an observation of 5 values, but observation_space.shape has 3"});
  ExpectReported(
      [&] {
        PythonEnv env{BridgeEnv("faulty_envs", "OldGymStep")};
        env.Reset(0, obs);
        env.Step(&action, obs);
      },
      {"step failed", "step must return (observation, reward, terminated, truncated, info)"});
  ExpectReported(
      [&] {
        PythonEnv env{BridgeEnv("faulty_envs", "NonFiniteObservation")};
        env.Reset(0, obs);
        env.Step(&action, obs);
      },
      {"step returned a non-finite observation: value 0"});
}

TEST(BridgeEnvTest, ReportsAChildThatExitsWithItsStatusAndLastOutput) {
  PythonEnv env{BridgeEnv("faulty_envs", "ExitsOnStep")};
  float obs[3];
  env.Reset(0, obs);
  const float action = 0;
  ExpectReported(
      [&] { env.Step(&action, obs); },
      {"python env 'faulty_envs.ExitsOnStep'", "closed the connection before answering step",
       "exited with status 7", "ExitsOnStep: leaving now"});
}

TEST(BridgeEnvTest, KillsAChildThatDoesNotAnswerInTime) {
  config::EnvConfig config = BridgeEnv("faulty_envs", "HangsOnStep");
  config.mutable_python()->set_timeout_s(0.5);
  PythonEnv env{config};
  float obs[3];
  env.Reset(0, obs);
  const float action = 0;
  const auto started = std::chrono::steady_clock::now();
  ExpectReported([&] { env.Step(&action, obs); },
                 {"python env 'faulty_envs.HangsOnStep'", "did not answer step within 0.5 s",
                  "killed by signal 9"});
  EXPECT_LT(std::chrono::steady_clock::now() - started, std::chrono::seconds(5));
}

TEST(BridgeEnvTest, ReportsAPythonThatCannotBeStarted) {
  config::EnvConfig config = PythonDoubleIntegrator();
  config.mutable_python()->set_executable("/nonexistent/python3");
  ExpectReported([&] { PythonEnv env{config}; },
                 {"python env 'toy_double_integrator.DoubleIntegrator'",
                  "cannot start '/nonexistent/python3'"});
}

TEST(BridgeEnvTest, RejectsIncompleteConfigsBeforeStartingAnything) {
  config::EnvConfig no_module = BridgeEnv("", "Env");
  EXPECT_THROW(PythonEnv{no_module}, std::invalid_argument);
  config::EnvConfig no_class = BridgeEnv("faulty_envs", "");
  EXPECT_THROW(PythonEnv{no_class}, std::invalid_argument);
  config::EnvConfig no_time = BridgeEnv("faulty_envs", "Counter");
  no_time.mutable_python()->set_timeout_s(0);
  EXPECT_THROW(PythonEnv{no_time}, std::invalid_argument);
  // An object without a step limit needs env.max_episode_steps.
  EXPECT_THROW(PythonEnv{BridgeEnv("faulty_envs", "NoStepLimit")}, std::invalid_argument);
  config::EnvConfig limited = BridgeEnv("faulty_envs", "NoStepLimit");
  limited.set_max_episode_steps(7);
  EXPECT_EQ(PythonEnv{limited}.spec().max_episode_steps, 7);
  EXPECT_TRUE(ChildProcesses().empty());
}

TEST(BridgeEnvTest, RejectsANonFiniteAction) {
  PythonEnv env{BridgeEnv("faulty_envs", "Counter")};
  float obs[3];
  env.Reset(0, obs);
  const float action = std::nanf("");
  EXPECT_THROW(env.Step(&action, obs), std::invalid_argument);
}

TEST(BridgeEnvTest, MetaDriveExampleConfigIsValidAndNamesTheFailureKeys) {
  const config::RunConfig config = LoadRunConfig(UNTHROTTLE_BRIDGE_METADRIVE_CONFIG);
  EXPECT_EQ(config.env().name(), "python");
  EXPECT_EQ(config.env().python().module(), "metadrive_adapter");
  EXPECT_EQ(config.env().python().callable(), "MetaDriveAdapter");
  ASSERT_EQ(config.env().python().crash_info_keys_size(), 2);
  EXPECT_EQ(config.env().python().crash_info_keys(0), "crash_vehicle");
  EXPECT_EQ(config.env().python().crash_info_keys(1), "crash_object");
  ASSERT_EQ(config.env().python().out_of_road_info_keys_size(), 1);
  EXPECT_EQ(config.env().python().out_of_road_info_keys(0), "out_of_road");
  EXPECT_GT(config.replay().max_step_lead(), config.actor().blame_history());
}

}  // namespace
}  // namespace unthrottle::actors
