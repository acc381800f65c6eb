#pragma once
// A test environment whose episodes end after a fixed number of steps in a chosen way.

#include <cstdint>

#include "actors/env.h"
#include "unthrottle/messages.pb.h"

namespace unthrottle::actors {

// Ends its episode after `length` steps in the way given: a failure, a success (terminated,
// no failure) or a time-out (truncated). The observation is the step count; actions are ignored.
class ScriptedEnv : public Env {
 public:
  enum class Ending { kCrash, kOutOfRoad, kSuccess, kTimeOut };
  ScriptedEnv(int length, Ending ending, bool has_failures, int act_dim = 2)
      : length_(length), ending_(ending) {
    spec_ = {"scripted", /*obs_dim=*/1, act_dim, /*max_episode_steps=*/length, has_failures};
  }
  const EnvSpec& spec() const override { return spec_; }
  void Reset(uint64_t seed, float* obs) override {
    steps_ = 0;
    obs[0] = 0;
  }
  StepResult Step(const float* action, float* next_obs) override {
    next_obs[0] = static_cast<float>(++steps_);
    StepResult result;
    result.reward = -1;
    if (steps_ < length_) return result;
    switch (ending_) {
      case Ending::kCrash:
        result.terminated = true;
        result.failure = msg::FAILURE_CRASH;
        break;
      case Ending::kOutOfRoad:
        result.terminated = true;
        result.failure = msg::FAILURE_OUT_OF_ROAD;
        break;
      case Ending::kSuccess:
        result.terminated = true;
        break;
      case Ending::kTimeOut:
        result.truncated = true;
        break;
    }
    return result;
  }
  int EvaluationEpisodes() const override { return 0; }
  void ResetEvaluation(int index, float* obs) override { Reset(0, obs); }

 private:
  EnvSpec spec_;
  int length_;
  Ending ending_;
  int steps_ = 0;
};

}  // namespace unthrottle::actors
