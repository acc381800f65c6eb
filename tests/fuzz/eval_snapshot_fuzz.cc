// An EvalSnapshot payload as the evaluator receives it: parsed like Subscriber<Msg> does, its
// weights loaded into an EigenPolicy and, when the policy's spaces are the environment's, run
// on the toy's fixed evaluation set (actors::Evaluate) as EvaluatorService::Evaluate does.
// Evaluation either fails with std::invalid_argument (a non-finite action) or gives metrics in
// their ranges: return in [-max_episode_steps, 0], rates and shares in [0, 1].
//
// The spaces check is the actor's (ActorService::HandleWeights); the evaluator has none of its
// own, and a snapshot of other spaces would make the policy read and write past the
// evaluation's buffers there (reported with this target, see tests/fuzz/README.md).

#include <cmath>
#include <memory>
#include <optional>
#include <stdexcept>
#include <vector>

#include "actors/env.h"
#include "actors/evaluation.h"
#include "actors/policy/eigen_policy.h"
#include "tests/fuzz/fuzz_target.h"

namespace unthrottle::fuzz {

Outcome FuzzEvalSnapshot(const uint8_t* data, size_t size) {
  msg::EvalSnapshot snapshot;
  if (size > INT32_MAX || !snapshot.ParseFromArray(data, static_cast<int>(size)))
    return Outcome::kRejected;
  config::EnvConfig env_config;
  env_config.set_name("double_integrator");
  const std::unique_ptr<actors::Env> probe = actors::MakeEnv(env_config);
  const actors::EnvSpec spec = probe->spec();

  std::optional<actors::EigenPolicy> policy;
  try {
    policy.emplace(snapshot.weights());
  } catch (const std::invalid_argument&) {
    return Outcome::kRejected;
  }
  if (policy->obs_dim() != spec.obs_dim || policy->act_dim() != spec.act_dim)
    return Outcome::kRejected;

  std::vector<float> mean_action;
  const actors::BatchPolicy act = [&](const float* obs, int n, float* action) {
    mean_action.resize(static_cast<size_t>(n) * policy->act_dim());
    policy->Act(obs, n, /*noise=*/nullptr, action, mean_action.data());
  };
  std::map<std::string, double> metrics;
  try {
    metrics = actors::Evaluate([&] { return actors::MakeEnv(env_config); }, act);
  } catch (const std::invalid_argument&) {
    return Outcome::kRejected;
  }
  for (const auto& [name, value] : metrics) {
    FUZZ_CHECK(std::isfinite(value), "metric " + name + " is not finite");
    if (name == "return") {
      FUZZ_CHECK(value <= 0 && value >= -spec.max_episode_steps,
                 "return " + std::to_string(value) + " outside [-max_episode_steps, 0]");
    } else {
      FUZZ_CHECK(value >= 0 && value <= 1, name + " " + std::to_string(value) + " outside [0, 1]");
    }
  }
  FUZZ_CHECK(metrics.count("return") && metrics.count("reach_rate"), "metrics missing");
  return Outcome::kAccepted;
}

}  // namespace unthrottle::fuzz
