#include <dlfcn.h>

#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/this_binary.h"
#include "learner/backend.h"
#include "learner/eigen/eigen_backend.h"
#include "learner/torch/torch_backend.h"

namespace unthrottle::learner {
namespace {

// Where the LibTorch backend module may be, in the order tried: $UNTHROTTLE_TORCH_BACKEND
// alone when it is set, else beside this binary (the build puts every binary and the module in
// one folder) and where the build made it.
std::vector<std::string> TorchModuleCandidates() {
  if (const char* chosen = std::getenv("UNTHROTTLE_TORCH_BACKEND"); chosen && *chosen)
    return {chosen};
  return {(ThisBinaryDir() / UNTHROTTLE_TORCH_BACKEND_FILE).string(),
          UNTHROTTLE_TORCH_BACKEND_MODULE};
}

// Loads the module once per process and keeps it (LibTorch is never unloaded).
TorchBackendEntry LoadTorchBackend() {
  static std::once_flag loaded;
  static TorchBackendEntry entry = nullptr;
  static std::string failure;
  std::call_once(loaded, [] {
    for (const std::string& path : TorchModuleCandidates()) {
      if (!std::filesystem::exists(path)) {
        failure += "\n  " + path + ": no such file";
        continue;
      }
      void* module = ::dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
      if (module == nullptr) {
        failure += "\n  " + path + ": " + ::dlerror();
        continue;
      }
      entry = reinterpret_cast<TorchBackendEntry>(::dlsym(module, kTorchBackendEntry));
      if (entry != nullptr) return;
      failure += "\n  " + path + ": no symbol " + kTorchBackendEntry;
    }
  });
  if (entry == nullptr)
    throw std::runtime_error("sac.backend \"torch\": cannot load the LibTorch backend module" +
                             failure + "\n(set UNTHROTTLE_TORCH_BACKEND to its path)");
  return entry;
}

}  // namespace

std::unique_ptr<LearnerBackend> MakeLearnerBackend(int obs_dim, int act_dim,
                                                   const config::SacConfig& sac,
                                                   uint64_t run_seed) {
  const SacParams params = ResolveSacParams(obs_dim, act_dim, sac);
  if (sac.backend() == "torch")
    return std::unique_ptr<LearnerBackend>(LoadTorchBackend()(params, run_seed));
  if (sac.backend() == "eigen") return MakeEigenBackend(params, run_seed);
  throw std::invalid_argument("sac.backend: unknown backend \"" + sac.backend() +
                              "\" (expected \"torch\" or \"eigen\")");
}

}  // namespace unthrottle::learner
