#include "actors/envs/python/python_env.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <string>

namespace unthrottle::actors {
namespace {

// Where the build put the server script and the generated bridge_pb2 module
// (actors/envs/python/bridge.cmake).
constexpr char kServerScript[] = UNTHROTTLE_BRIDGE_SERVER;
constexpr char kProtoDir[] = UNTHROTTLE_BRIDGE_PYTHON_DIR;

// Close and the child's exit may take this long before it is killed.
constexpr double kCloseTimeoutS = 5;
constexpr double kExitGraceS = 2;

// Validates what must hold before a process is started; returns the name used in errors.
std::string CheckedName(const config::EnvConfig& config) {
  const auto bad = [](const std::string& field, const std::string& problem) {
    return std::invalid_argument("env." + field + ": " + problem + " (env.name 'python')");
  };
  const config::PythonEnvConfig& python = config.python();
  if (python.module().empty()) throw bad("python.module", "must name a Python module");
  if (python.callable().empty()) {
    throw bad("python.callable",
              "must name a class or factory of module '" + python.module() + "'");
  }
  if (!(python.timeout_s() > 0) || !std::isfinite(python.timeout_s())) {
    throw bad("python.timeout_s",
              "must be positive and finite (got " + std::to_string(python.timeout_s()) + ")");
  }
  if (config.max_episode_steps() < 0) {
    throw bad("max_episode_steps",
              "must be >= 0 (got " + std::to_string(config.max_episode_steps()) + ")");
  }
  if (python.eval_episodes() < 0) {
    throw bad("python.eval_episodes",
              "must be >= 0 (got " + std::to_string(python.eval_episodes()) + ")");
  }
  return "python env '" + python.module() + "." + python.callable() + "'";
}

// Starts bridge_server.py; a failure to start is the environment's error.
BridgeProcess StartServer(const std::string& name, const config::PythonEnvConfig& config) {
  try {
    return BridgeProcess(name, {config.executable(), kServerScript, "--fd",
                                std::to_string(BridgeProcess::kChildFd), "--proto-dir", kProtoDir});
  } catch (const BridgeProcessError& error) {
    throw PythonEnvError(error.what());
  }
}

const char* KindName(bridge::Response::KindCase kind) {
  switch (kind) {
    case bridge::Response::kSpaces:
      return "spaces";
    case bridge::Response::kObservation:
      return "observation";
    case bridge::Response::kTransition:
      return "transition";
    case bridge::Response::kClosed:
      return "closed";
    case bridge::Response::kError:
      return "error";
    case bridge::Response::KIND_NOT_SET:
      break;
  }
  return "nothing";
}

bool Nonzero(const google::protobuf::Map<std::string, double>& info,
             const std::vector<std::string>& keys) {
  for (const std::string& key : keys) {
    const auto found = info.find(key);
    if (found != info.end() && found->second != 0) return true;
  }
  return false;
}

}  // namespace

PythonEnv::PythonEnv(const config::EnvConfig& config)
    : name_(CheckedName(config)),
      timeout_s_(config.python().timeout_s()),
      process_(StartServer(name_, config.python())),
      crash_keys_(config.python().crash_info_keys().begin(),
                  config.python().crash_info_keys().end()),
      out_of_road_keys_(config.python().out_of_road_info_keys().begin(),
                        config.python().out_of_road_info_keys().end()),
      score_key_(config.python().score_info_key()) {
  const config::PythonEnvConfig& python = config.python();
  bridge::Open& open = *request_.mutable_open();
  open.set_module(python.module());
  open.set_callable(python.callable());
  open.set_kwargs_json(python.kwargs());
  for (const std::string& folder : python.path()) open.add_path(folder);
  for (const std::string& key : crash_keys_) open.add_info_keys(key);
  for (const std::string& key : out_of_road_keys_) open.add_info_keys(key);
  if (!score_key_.empty()) open.add_info_keys(score_key_);
  Exchange("open", bridge::Response::kSpaces);
  const bridge::Spaces& spaces = response_.spaces();

  int64_t obs_dim = spaces.observation_shape().empty() ? 0 : 1;
  for (int32_t n : spaces.observation_shape()) {
    obs_dim = n > 0 && obs_dim <= (1 << 20) ? obs_dim * n : 0;
  }
  if (obs_dim <= 0 || obs_dim > (1 << 20)) {
    Fail("observation_space.shape must be a non-empty shape of positive sizes (got " +
         std::to_string(spaces.observation_shape_size()) + " sizes, " + std::to_string(obs_dim) +
         " values)");
  }
  const int act_dim = spaces.action_low_size();
  if (act_dim == 0 || spaces.action_high_size() != act_dim) {
    Fail("action_space must have as many high bounds as low bounds, at least one (got " +
         std::to_string(act_dim) + " low, " + std::to_string(spaces.action_high_size()) + " high)");
  }
  for (int d = 0; d < act_dim; ++d) {
    const double low = spaces.action_low(d), high = spaces.action_high(d);
    if (!std::isfinite(low) || !std::isfinite(high) || !(low < high)) {
      Fail("action_space dimension " + std::to_string(d) + " has bounds [" + std::to_string(low) +
           ", " + std::to_string(high) + "]; they must be finite with low < high");
    }
    action_center_.push_back(0.5 * (low + high));
    action_half_width_.push_back(0.5 * (high - low));
  }

  spec_.name = "python:" + python.module() + "." + python.callable();
  spec_.obs_dim = static_cast<int>(obs_dim);
  spec_.act_dim = act_dim;
  spec_.max_episode_steps =
      config.max_episode_steps() > 0 ? config.max_episode_steps() : spaces.max_episode_steps();
  spec_.has_failures = !crash_keys_.empty() || !out_of_road_keys_.empty();
  if (spec_.max_episode_steps <= 0) {
    process_.Stop(kExitGraceS);
    throw std::invalid_argument("env.max_episode_steps: " + name_ +
                                " has no step limit of its own (spec.max_episode_steps or "
                                "max_episode_steps); set env.max_episode_steps");
  }
  const int own = spaces.evaluation_episodes();
  const int wanted = python.eval_episodes();
  if (own > 0 && wanted > own) {
    process_.Stop(kExitGraceS);
    throw std::invalid_argument("env.python.eval_episodes: " + std::to_string(wanted) +
                                " is more than the " + std::to_string(own) + " of " + name_ +
                                "'s own evaluation set");
  }
  evaluation_episodes_ = wanted > 0 ? wanted : own > 0 ? own : kDefaultEvaluationEpisodes;
  spdlog::debug("{}: serving {} (pid {}): obs_dim {}, act_dim {}, step limit {}", name_,
                spaces.description(), process_.pid(), spec_.obs_dim, spec_.act_dim,
                spec_.max_episode_steps);
}

PythonEnv::~PythonEnv() {
  try {
    if (process_.running()) {
      request_.Clear();
      request_.mutable_close();
      process_.Call(request_, response_, std::min(timeout_s_, kCloseTimeoutS), "close");
    }
  } catch (const std::exception& error) {
    spdlog::warn("{}", error.what());
  }
  process_.Stop(kExitGraceS);
}

void PythonEnv::Fail(const std::string& problem) {
  process_.Stop(kExitGraceS);
  std::string message = name_ + ": " + problem;
  const std::string tail = process_.OutputTail();
  if (!tail.empty()) message += "\n--- its last output ---\n" + tail;
  throw PythonEnvError(message);
}

void PythonEnv::Exchange(const std::string& what, bridge::Response::KindCase expected) {
  response_.Clear();
  try {
    process_.Call(request_, response_, timeout_s_, what);
  } catch (const BridgeProcessError& error) {
    throw PythonEnvError(error.what());
  }
  if (response_.kind_case() == bridge::Response::kError) {
    const bridge::Error& error = response_.error();
    std::string problem = error.stage() + " failed: " + error.message();
    if (!error.traceback().empty()) problem += "\n" + error.traceback();
    while (!problem.empty() && problem.back() == '\n') problem.pop_back();
    Fail(problem);
  }
  if (response_.kind_case() != expected) {
    Fail("answered " + what + " with " + KindName(response_.kind_case()) + " instead of " +
         KindName(expected));
  }
}

void PythonEnv::TakeObservation(const google::protobuf::RepeatedField<double>& values,
                                const std::string& what, float* obs) {
  if (values.size() != spec_.obs_dim) {
    Fail(what + " returned an observation of " + std::to_string(values.size()) +
         " values, but observation_space.shape has " + std::to_string(spec_.obs_dim));
  }
  for (int i = 0; i < spec_.obs_dim; ++i) {
    if (!std::isfinite(values[i])) {
      Fail(what + " returned a non-finite observation: value " + std::to_string(i) + " is " +
           std::to_string(values[i]));
    }
    obs[i] = static_cast<float>(values[i]);
  }
}

void PythonEnv::StartEpisode(const std::string& what, float* obs) {
  Exchange(what, bridge::Response::kObservation);
  TakeObservation(response_.observation().observation(), what, obs);
  steps_ = 0;
  done_ = false;
}

void PythonEnv::Reset(uint64_t seed, float* obs) {
  request_.Clear();
  request_.mutable_reset()->set_seed(seed);
  StartEpisode("reset", obs);
}

void PythonEnv::ResetEvaluation(int index, float* obs) {
  if (index < 0 || index >= evaluation_episodes_) {
    throw std::out_of_range(name_ + ": evaluation episode " + std::to_string(index) +
                            " is outside [0, " + std::to_string(evaluation_episodes_) + ")");
  }
  request_.Clear();
  bridge::Reset& reset = *request_.mutable_reset();
  reset.set_seed(static_cast<uint64_t>(index));
  reset.set_evaluation_index(index);
  StartEpisode("reset_evaluation", obs);
}

StepResult PythonEnv::Step(const float* action, float* next_obs) {
  if (done_) throw std::logic_error(name_ + ": Step after the end of an episode");
  request_.Clear();
  auto& values = *request_.mutable_step()->mutable_action();
  values.Reserve(spec_.act_dim);
  for (int d = 0; d < spec_.act_dim; ++d) {
    if (!std::isfinite(action[d])) {
      throw std::invalid_argument(name_ + ": non-finite action " + std::to_string(action[d]) +
                                  " in dimension " + std::to_string(d));
    }
    const double a = std::clamp(static_cast<double>(action[d]), -1.0, 1.0);
    values.Add(action_center_[d] + action_half_width_[d] * a);
  }
  Exchange("step", bridge::Response::kTransition);
  const bridge::Transition& transition = response_.transition();
  TakeObservation(transition.observation(), "step", next_obs);
  if (!std::isfinite(transition.reward())) {
    Fail("step returned a non-finite reward " + std::to_string(transition.reward()));
  }
  ++steps_;
  StepResult result;
  result.reward = static_cast<float>(transition.reward());
  result.score = transition.reward();
  if (!score_key_.empty()) {
    const auto score = transition.info().find(score_key_);
    if (score == transition.info().end() || !std::isfinite(score->second)) {
      Fail("step's info has no finite '" + score_key_ + "' (env.python.score_info_key)");
    }
    result.score = score->second;
  }
  result.terminated = transition.terminated();
  result.truncated =
      !result.terminated && (transition.truncated() || steps_ >= spec_.max_episode_steps);
  if (Nonzero(transition.info(), crash_keys_)) {
    result.failure = msg::FAILURE_CRASH;
  } else if (Nonzero(transition.info(), out_of_road_keys_)) {
    result.failure = msg::FAILURE_OUT_OF_ROAD;
  }
  done_ = result.terminated || result.truncated;
  return result;
}

}  // namespace unthrottle::actors
