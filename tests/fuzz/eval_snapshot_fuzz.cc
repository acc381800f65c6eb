// An EvalSnapshot payload as the evaluator receives it: parsed like Subscriber<Msg> does and
// evaluated as every mode evaluates one (deploy::EvaluateSnapshot) on the toy's fixed
// evaluation set. Evaluation either refuses it with std::invalid_argument (weights that do
// not parse, spaces that are not the environment's, a non-finite action) or gives metrics in
// their ranges: return in [-max_episode_steps, 0], rates and shares in [0, 1].

#include <cmath>
#include <memory>
#include <stdexcept>

#include "actors/env.h"
#include "deploy/snapshot_evaluation.h"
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

  msg::EvalResult result;
  try {
    result = deploy::EvaluateSnapshot(env_config, snapshot);
  } catch (const std::invalid_argument&) {
    return Outcome::kRejected;
  }
  const auto& metrics = result.metrics();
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
