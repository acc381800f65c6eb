#pragma once
// Gymnasium's Pendulum-v1 (gymnasium/envs/classic_control/pendulum.py), the standard swing-up
// benchmark: a pendulum hangs from a fixed point and a bounded torque must swing it up and
// hold it upright. Same dynamics, reward, start distribution and 200-step limit as
// Gymnasium, so returns are comparable with published Pendulum-v1 results.

#include <cstdint>

#include "actors/env.h"
#include "unthrottle/config.pb.h"

namespace unthrottle::actors {

class Pendulum : public Env {
 public:
  static constexpr double kMaxSpeed = 8.0;   // rad/s, |thdot| is clipped to it
  static constexpr double kMaxTorque = 2.0;  // N m, the action scale
  static constexpr double kDt = 0.05;        // seconds per step
  static constexpr double kMass = 1.0;       // kg
  static constexpr double kLength = 1.0;     // m
  static constexpr int kDefaultMaxSteps = 200;
  static constexpr int kEvaluationEpisodes = 10;

  // config.pendulum.g is the gravity (Gymnasium's g, default 10); config.max_episode_steps > 0
  // overrides the 200-step limit. Throws std::invalid_argument on a negative step limit or a
  // non-finite gravity.
  explicit Pendulum(const config::EnvConfig& config);

  const EnvSpec& spec() const override { return spec_; }
  // Start th ~ U[-pi, pi), thdot ~ U[-1, 1) from Rng(seed), th drawn first.
  // obs = (cos th, sin th, thdot) as float32.
  void Reset(uint64_t seed, float* obs) override;
  // The action in [-1, 1] is the torque in units of kMaxTorque: u = clip(2 a, -2, 2). Then,
  // as Gymnasium, from the state before the update:
  //   reward = -(AngleNormalize(th)^2 + 0.1 thdot^2 + 0.001 u^2)
  //   thdot' = clip(thdot + (3 g / (2 l) sin th + 3 / (m l^2) u) dt, -8, 8)
  //   th'    = th + thdot' dt            (th itself is never wrapped)
  // All in double, as Gymnasium computes it with numpy 1.x (numpy 2 rounds 3 u and 0.001 u^2
  // to float32, a difference far below the float32 observation's resolution).
  // score = reward. Never terminates; truncated at the step limit. Throws
  // std::invalid_argument on a non-finite action and std::logic_error after the end of an
  // episode.
  StepResult Step(const float* action, float* next_obs) override;

  // Ten fixed starts: evaluation episode i starts where Reset(i) does (seeds 0..9).
  // Throws std::out_of_range.
  int EvaluationEpisodes() const override { return kEvaluationEpisodes; }
  void ResetEvaluation(int index, float* obs) override;

  // x wrapped into [-pi, pi): ((x + pi) mod 2 pi) - pi with a floored modulo (numpy's %).
  static double AngleNormalize(double x);

 private:
  void Observe(float* obs) const;

  EnvSpec spec_;
  double g_;
  double th_ = 0;     // rad, 0 is upright
  double thdot_ = 0;  // rad/s
  int steps_ = 0;
  bool done_ = true;
};

}  // namespace unthrottle::actors
