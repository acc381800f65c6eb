#include <stdexcept>

#include "learner/backend.h"
#include "learner/eigen/eigen_backend.h"
#include "learner/torch/torch_backend.h"

namespace unthrottle::learner {

std::unique_ptr<LearnerBackend> MakeLearnerBackend(int obs_dim, int act_dim,
                                                   const config::SacConfig& sac,
                                                   uint64_t run_seed) {
  const SacParams params = ResolveSacParams(obs_dim, act_dim, sac);
  if (sac.backend() == "torch") return MakeTorchBackend(params, run_seed);
  if (sac.backend() == "eigen") return MakeEigenBackend(params, run_seed);
  throw std::invalid_argument("sac.backend: unknown backend \"" + sac.backend() +
                              "\" (expected \"torch\" or \"eigen\")");
}

}  // namespace unthrottle::learner
