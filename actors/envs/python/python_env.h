#pragma once
// An environment written in Python ("python" in MakeEnv): any object with Gymnasium's
// reset/step interface, served by bridge_server.py in a child process of its own, one
// request at a time (proto/unthrottle/bridge.proto). README.md beside this file says how to
// write one, how to run one, and how MetaDrive is served.
//
// From config (config.proto, EnvConfig.python): module and callable name the callable that
// makes the object, called with the keyword arguments of kwargs (JSON); path goes in front
// of the child's sys.path; executable runs it. Each request (start-up included) must be
// answered within timeout_s.
//
// The child is started by the constructor and ended by the destructor (Close, then a kill
// after a short grace), and reaped in every case. Whatever goes wrong on the Python side (an
// import error, an exception, an answer of the wrong shape, a non-finite number, a crash, a
// timeout) throws PythonEnvError naming the module and class, the request, how the process
// ended and its last lines of output (the Python traceback included); the child is stopped
// and reaped before the throw, and every later call throws too.

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "actors/env.h"
#include "actors/envs/python/bridge_process.h"
#include "unthrottle/bridge.pb.h"
#include "unthrottle/config.pb.h"

namespace unthrottle::actors {

class PythonEnvError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class PythonEnv : public Env {
 public:
  // Evaluation episodes of an object without an evaluation set of its own.
  static constexpr int kDefaultEvaluationEpisodes = 10;

  // Starts the child and opens the object. The spec: obs_dim = the product of
  // observation_space.shape, act_dim = the length of action_space.low (finite bounds, low <
  // high), max_episode_steps = env.max_episode_steps if > 0, else the object's own (its
  // spec.max_episode_steps or max_episode_steps); has_failures when any failure info key is
  // configured; name "python:<module>.<class>". Throws std::invalid_argument on a bad config
  // (no module or callable, neither step limit, python.eval_episodes beyond the object's own
  // set) and PythonEnvError when the object cannot be opened.
  explicit PythonEnv(const config::EnvConfig& config);
  ~PythonEnv() override;

  const EnvSpec& spec() const override { return spec_; }
  // env.reset(seed=seed).
  void Reset(uint64_t seed, float* obs) override;
  // Clips the action to [-1, 1] and maps it linearly onto the action space's box, [-1, 1] to
  // [low, high] (identity for a [-1, 1] box), then env.step. reward = the step's reward;
  // score = info[python.score_info_key] when that is set, else the reward. The episode is
  // truncated when the object says so, or at max_episode_steps. failure = FAILURE_CRASH when
  // an info value of python.crash_info_keys is nonzero, else FAILURE_OUT_OF_ROAD when one of
  // python.out_of_road_info_keys is.
  // Throws std::invalid_argument on a non-finite action, std::logic_error after the end of an
  // episode, PythonEnvError.
  StepResult Step(const float* action, float* next_obs) override;

  // python.eval_episodes if > 0, else the size of the object's own evaluation set
  // (evaluation_episodes), else kDefaultEvaluationEpisodes.
  int EvaluationEpisodes() const override { return evaluation_episodes_; }
  // env.reset_evaluation(index) when the object has its own evaluation set, else
  // env.reset(seed=index). Throws std::out_of_range, PythonEnvError.
  void ResetEvaluation(int index, float* obs) override;

 private:
  // Sends request_ and reads response_; throws PythonEnvError (the child stopped) when the
  // process fails or answers with an Error or with another kind than `expected`.
  void Exchange(const std::string& what, bridge::Response::KindCase expected);
  // Stops the child and throws PythonEnvError(name: problem + its last output).
  [[noreturn]] void Fail(const std::string& problem);
  // Copies a reply's observation into obs after checking its size and values.
  void TakeObservation(const google::protobuf::RepeatedField<double>& values,
                       const std::string& what, float* obs);
  void StartEpisode(const std::string& what, float* obs);

  const std::string name_;  // "python env 'module.Class'"
  const double timeout_s_;
  BridgeProcess process_;
  EnvSpec spec_;
  std::vector<double> action_center_, action_half_width_;
  std::vector<std::string> crash_keys_, out_of_road_keys_;
  std::string score_key_;
  int evaluation_episodes_ = 0;
  int steps_ = 0;
  bool done_ = true;
  bridge::Request request_;
  bridge::Response response_;
};

}  // namespace unthrottle::actors
