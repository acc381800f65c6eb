#include <stdexcept>

#include "learner/backend.h"
#include "learner/torch/torch_backend.h"

namespace unthrottle::learner {

std::unique_ptr<LearnerBackend> MakeLearnerBackend(int obs_dim, int act_dim,
                                                   const config::SacConfig& sac,
                                                   uint64_t run_seed) {
  const SacParams params = ResolveSacParams(obs_dim, act_dim, sac);
  if (sac.backend() == "torch") return MakeTorchBackend(params, run_seed);
  if (sac.backend() == "eigen")
    throw std::invalid_argument(
        "sac.backend: \"eigen\" is not built into this learner yet; use \"torch\"");
  throw std::invalid_argument("sac.backend: unknown backend \"" + sac.backend() +
                              "\" (expected \"torch\" or \"eigen\")");
}

}  // namespace unthrottle::learner
