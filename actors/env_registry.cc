// MakeEnv: environment names to factories. A new environment adds one line to the table.

#include <functional>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>

#include "actors/env.h"
#include "actors/envs/drive/drive_env.h"
#include "actors/envs/pendulum/pendulum.h"
#include "actors/envs/python/python_env.h"
#include "actors/envs/toy/double_integrator.h"

namespace unthrottle::actors {
namespace {

using EnvFactory = std::function<std::unique_ptr<Env>(const config::EnvConfig&)>;

template <class E>
std::unique_ptr<Env> Make(const config::EnvConfig& config) {
  return std::make_unique<E>(config);
}

const std::map<std::string, EnvFactory>& Registry() {
  static const std::map<std::string, EnvFactory> registry = {
      {"double_integrator", Make<DoubleIntegrator>},
      {"drive", Make<DriveEnv>},
      {"pendulum", Make<Pendulum>},
      {"python", Make<PythonEnv>},
  };
  return registry;
}

}  // namespace

std::unique_ptr<Env> MakeEnv(const config::EnvConfig& config) {
  const auto& registry = Registry();
  const auto found = registry.find(config.name());
  if (found == registry.end()) {
    std::string known;
    for (const auto& [name, factory] : registry) known += (known.empty() ? "" : ", ") + name;
    throw std::invalid_argument("env.name: unknown environment '" + config.name() +
                                "' (known: " + known + ")");
  }
  return found->second(config);
}

}  // namespace unthrottle::actors
