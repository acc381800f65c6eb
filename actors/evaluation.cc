#include "actors/evaluation.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <vector>

namespace unthrottle::actors {
namespace {

double Percentile(std::vector<float> values, double q) {
  std::sort(values.begin(), values.end());
  const double h = q * static_cast<double>(values.size() - 1);
  const std::size_t low = static_cast<std::size_t>(std::floor(h));
  const std::size_t high = std::min(low + 1, values.size() - 1);
  return values[low] + (h - static_cast<double>(low)) * (double{values[high]} - values[low]);
}

struct Episode {
  std::unique_ptr<Env> env;
  double score = 0;
  bool terminated = false;
  msg::FailureKind failure = msg::FAILURE_NONE;
};

}  // namespace

std::map<std::string, double> Evaluate(const EnvFactory& make_env, const BatchPolicy& policy) {
  std::vector<Episode> episodes(1);
  episodes[0].env = make_env();
  if (!episodes[0].env) throw std::invalid_argument("Evaluate: the environment factory made none");
  const EnvSpec spec = episodes[0].env->spec();
  const int count = episodes[0].env->EvaluationEpisodes();
  const int obs_dim = spec.obs_dim;
  const int act_dim = spec.act_dim;
  if (count <= 0) {
    throw std::invalid_argument("Evaluate: " + spec.name + " has no evaluation episodes");
  }
  episodes.resize(count);
  for (int i = 1; i < count; ++i) {
    episodes[i].env = make_env();
    if (!episodes[i].env)
      throw std::invalid_argument("Evaluate: the environment factory made none");
  }

  // Rows of the running episodes, compacted so that one policy call covers them all.
  std::vector<float> obs(static_cast<std::size_t>(count) * obs_dim);
  std::vector<float> next_obs(obs_dim);
  std::vector<float> actions(static_cast<std::size_t>(count) * act_dim);
  std::vector<int> running(count);
  for (int i = 0; i < count; ++i) {
    episodes[i].env->ResetEvaluation(i, &obs[static_cast<std::size_t>(i) * obs_dim]);
    running[i] = i;
  }

  std::vector<float> abs_actions;
  for (int step = 0; !running.empty(); ++step) {
    const int n = static_cast<int>(running.size());
    policy(obs.data(), n, actions.data());
    std::vector<int> still_running;
    still_running.reserve(running.size());
    for (int row = 0; row < n; ++row) {
      float* action = &actions[static_cast<std::size_t>(row) * act_dim];
      Episode& episode = episodes[running[row]];
      for (int d = 0; d < act_dim; ++d) {
        if (!std::isfinite(action[d])) {
          throw std::invalid_argument("Evaluate: the policy returned a non-finite action for " +
                                      spec.name + " evaluation episode " +
                                      std::to_string(running[row]) + " at step " +
                                      std::to_string(step));
        }
        action[d] = std::clamp(action[d], -1.0f, 1.0f);
        abs_actions.push_back(std::abs(action[d]));
      }
      const StepResult result = episode.env->Step(action, next_obs.data());
      episode.score += result.score;
      if (result.terminated || result.truncated) {
        episode.terminated = result.terminated;
        episode.failure = result.failure;
      } else {
        std::copy(next_obs.begin(), next_obs.end(),
                  obs.begin() + static_cast<std::ptrdiff_t>(still_running.size()) * obs_dim);
        still_running.push_back(running[row]);
      }
    }
    running.swap(still_running);
  }

  double score_sum = 0;
  int reached = 0, crashed = 0, off_road = 0;
  for (const Episode& episode : episodes) {
    score_sum += episode.score;
    if (episode.terminated && episode.failure == msg::FAILURE_NONE) ++reached;
    if (episode.failure == msg::FAILURE_CRASH) ++crashed;
    if (episode.failure == msg::FAILURE_OUT_OF_ROAD) ++off_road;
  }
  double abs_sum = 0;
  int saturated = 0;
  for (float a : abs_actions) {
    abs_sum += a;
    if (a >= kSaturatedAction) ++saturated;
  }
  const double episodes_n = count;
  const double actions_n = static_cast<double>(abs_actions.size());
  std::map<std::string, double> metrics = {
      {"return", score_sum / episodes_n},
      {"reach_rate", reached / episodes_n},
      {"mean_abs_action", abs_sum / actions_n},
      {"sat_frac", saturated / actions_n},
      {"p95_abs_action", Percentile(std::move(abs_actions), 0.95)},
  };
  if (spec.has_failures) {
    metrics["collision_rate"] = crashed / episodes_n;
    metrics["out_of_road_rate"] = off_road / episodes_n;
    metrics["success_rate"] = reached / episodes_n;
  }
  return metrics;
}

}  // namespace unthrottle::actors
