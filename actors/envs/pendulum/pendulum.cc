#include "actors/envs/pendulum/pendulum.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "common/seeding.h"

namespace unthrottle::actors {
namespace {

constexpr double kPi = 3.14159265358979323846;

}  // namespace

Pendulum::Pendulum(const config::EnvConfig& config) : g_(config.pendulum().g()) {
  if (config.max_episode_steps() < 0) {
    throw std::invalid_argument("env.max_episode_steps: must be >= 0 for pendulum (got " +
                                std::to_string(config.max_episode_steps()) + ")");
  }
  if (!std::isfinite(g_)) {
    throw std::invalid_argument("env.pendulum.g: must be finite (got " + std::to_string(g_) + ")");
  }
  spec_.name = "pendulum";
  spec_.obs_dim = 3;
  spec_.act_dim = 1;
  spec_.max_episode_steps =
      config.max_episode_steps() > 0 ? config.max_episode_steps() : kDefaultMaxSteps;
  spec_.has_failures = false;
}

double Pendulum::AngleNormalize(double x) {
  double wrapped = std::fmod(x + kPi, 2 * kPi);
  if (wrapped < 0) wrapped += 2 * kPi;
  return wrapped - kPi;
}

void Pendulum::Observe(float* obs) const {
  obs[0] = static_cast<float>(std::cos(th_));
  obs[1] = static_cast<float>(std::sin(th_));
  obs[2] = static_cast<float>(thdot_);
}

void Pendulum::Reset(uint64_t seed, float* obs) {
  Rng rng(seed);
  th_ = rng.Uniform(-kPi, kPi);
  thdot_ = rng.Uniform(-1.0, 1.0);
  steps_ = 0;
  done_ = false;
  Observe(obs);
}

void Pendulum::ResetEvaluation(int index, float* obs) {
  if (index < 0 || index >= kEvaluationEpisodes) {
    throw std::out_of_range("pendulum: evaluation episode " + std::to_string(index) +
                            " is outside [0, " + std::to_string(kEvaluationEpisodes) + ")");
  }
  Reset(static_cast<uint64_t>(index), obs);
}

StepResult Pendulum::Step(const float* action, float* next_obs) {
  if (done_) throw std::logic_error("pendulum: Step after the end of an episode");
  if (!std::isfinite(action[0])) {
    throw std::invalid_argument("pendulum: non-finite action " + std::to_string(action[0]));
  }
  const double u = std::clamp(kMaxTorque * static_cast<double>(action[0]), -kMaxTorque, kMaxTorque);
  const double angle = AngleNormalize(th_);
  const double cost = angle * angle + 0.1 * (thdot_ * thdot_) + 0.001 * (u * u);

  const double gravity = 3.0 * g_ / (2.0 * kLength) * std::sin(th_);
  thdot_ = std::clamp(thdot_ + (gravity + 3.0 / (kMass * kLength * kLength) * u) * kDt, -kMaxSpeed,
                      kMaxSpeed);
  th_ += thdot_ * kDt;
  ++steps_;

  StepResult result;
  result.reward = static_cast<float>(-cost);
  result.score = -cost;
  result.truncated = steps_ >= spec_.max_episode_steps;
  done_ = result.truncated;
  Observe(next_obs);
  return result;
}

}  // namespace unthrottle::actors
