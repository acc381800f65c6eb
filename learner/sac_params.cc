#include "learner/sac_params.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include "common/run_config.h"

namespace unthrottle::learner {
namespace {

void Require(bool condition, const std::string& field, const std::string& message) {
  if (!condition) throw std::invalid_argument(field + ": " + message);
}

}  // namespace

SacParams ResolveSacParams(int obs_dim, int act_dim, const config::SacConfig& sac) {
  Require(obs_dim > 0, "env.obs_dim", "must be positive (got " + std::to_string(obs_dim) + ")");
  Require(act_dim > 0, "env.act_dim", "must be positive (got " + std::to_string(act_dim) + ")");
  SacParams params;
  params.obs_dim = obs_dim;
  params.act_dim = act_dim;
  params.hidden = HiddenSizes(sac);
  for (int size : params.hidden)
    Require(size > 0, "sac.hidden",
            "layer sizes must be positive (got " + std::to_string(size) + ")");
  params.learning_rate = sac.learning_rate();
  Require(params.learning_rate > 0, "sac.learning_rate", "must be positive");
  params.gamma = sac.gamma();
  Require(params.gamma >= 0 && params.gamma <= 1, "sac.gamma", "must be in [0, 1]");
  params.tau = sac.tau();
  Require(params.tau > 0 && params.tau <= 1, "sac.tau", "must be in (0, 1]");
  params.entropy = sac.entropy();
  params.initial_log_alpha = sac.initial_log_alpha();
  Require(std::isfinite(params.initial_log_alpha), "sac.initial_log_alpha", "must be finite");
  params.target_entropy = sac.has_target_entropy() ? sac.target_entropy() : -act_dim;
  Require(std::isfinite(params.target_entropy), "sac.target_entropy", "must be finite");
  params.bypass_off = sac.bypass_off();
  params.a_on = sac.a_on();
  params.delta = sac.delta();
  Require(params.a_on >= 0 && params.a_on <= 1, "sac.a_on", "must be in [0, 1]");
  Require(params.delta >= 0 && params.delta <= 1 - params.a_on, "sac.delta",
          "must be in [0, 1 - a_on]");
  params.bypass_dims.assign(act_dim, sac.bypass_dims().empty());
  for (int dim : sac.bypass_dims()) {
    Require(dim >= 0 && dim < act_dim, "sac.bypass_dims",
            "dimension " + std::to_string(dim) +
                " is not in [0, act_dim = " + std::to_string(act_dim) + ")");
    params.bypass_dims[dim] = true;
  }
  params.num_threads = sac.num_threads();
  Require(params.num_threads > 0, "sac.num_threads", "must be positive");
  return params;
}

}  // namespace unthrottle::learner
