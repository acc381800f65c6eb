#include "learner/blas_info.h"

#include <dlfcn.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace unthrottle::learner {
namespace {

template <class Function>
Function* Find(const char* name) {
  return reinterpret_cast<Function*>(::dlsym(RTLD_DEFAULT, name));
}

}  // namespace

BlasInfo DescribeBlas() {
  BlasInfo info;
  std::ifstream maps("/proc/self/maps");
  std::string line;
  while (std::getline(maps, line)) {
    const size_t slash = line.find('/');
    if (slash == std::string::npos) continue;
    const std::string path = line.substr(slash);
    const std::string file = path.substr(path.rfind('/') + 1);
    if (file.find("blas") == std::string::npos) continue;
    if (std::find(info.libraries.begin(), info.libraries.end(), path) == info.libraries.end())
      info.libraries.push_back(path);
  }
  if (auto* corename = Find<char*()>("openblas_get_corename")) info.openblas_corename = corename();
  if (auto* config = Find<char*()>("openblas_get_config")) info.openblas_config = config();
  if (auto* threads = Find<int()>("openblas_get_num_threads")) info.openblas_threads = threads();
  if (const char* env = std::getenv("OPENBLAS_CORETYPE")) info.coretype_env = env;
  return info;
}

std::string FormatBlasInfo(const BlasInfo& info) {
  std::ostringstream out;
  out << "BLAS libraries mapped:";
  if (info.libraries.empty()) out << " none";
  for (const auto& library : info.libraries) out << "\n  " << library;
  out << "\nOpenBLAS core: "
      << (info.openblas_corename.empty() ? "(not OpenBLAS)" : info.openblas_corename);
  if (!info.openblas_config.empty()) out << "\nOpenBLAS config: " << info.openblas_config;
  if (info.openblas_threads > 0) out << "\nOpenBLAS threads: " << info.openblas_threads;
  out << "\nOPENBLAS_CORETYPE: " << (info.coretype_env.empty() ? "(unset)" : info.coretype_env);
  return out.str();
}

bool SetBlasThreads(int threads) {
  auto* set = Find<void(int)>("openblas_set_num_threads");
  if (set == nullptr) return false;
  set(threads);
  return true;
}

bool StopBlasThreads() {
  auto* shutdown = Find<int()>("blas_thread_shutdown_");
  if (shutdown == nullptr) return false;
  shutdown();
  return true;
}

}  // namespace unthrottle::learner
