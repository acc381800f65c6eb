#pragma once
// Helpers of the Python bridge's tests: configs for the Python environments in
// tests/actors/bridge_envs/ and a look at this process's children.

#include <dirent.h>
#include <unistd.h>

#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "unthrottle/config.pb.h"

namespace unthrottle::actors::testing {

// An EnvConfig for callable `callable` of module `module` in tests/actors/bridge_envs.
inline config::EnvConfig BridgeEnv(const std::string& module, const std::string& callable,
                                   const std::string& kwargs_json = "{}") {
  config::EnvConfig config;
  config.set_name("python");
  config.mutable_python()->set_module(module);
  config.mutable_python()->set_callable(callable);
  config.mutable_python()->set_kwargs(kwargs_json);
  config.mutable_python()->add_path(UNTHROTTLE_BRIDGE_TEST_ENVS);
  config.mutable_python()->set_timeout_s(20);
  return config;
}

// The Python double integrator, scored like the native one (-1 per step).
inline config::EnvConfig PythonDoubleIntegrator() {
  config::EnvConfig config = BridgeEnv("toy_double_integrator", "DoubleIntegrator");
  config.mutable_python()->set_score_info_key("score");
  return config;
}

// The processes whose parent is this one, zombies included, from /proc/<pid>/stat.
inline std::vector<int> ChildProcesses() {
  std::vector<int> children;
  DIR* proc = opendir("/proc");
  if (proc == nullptr) return children;
  const int self = getpid();
  while (const dirent* entry = readdir(proc)) {
    const std::string name = entry->d_name;
    if (name.empty() || name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::ifstream stat("/proc/" + name + "/stat");
    std::string line;
    if (!std::getline(stat, line)) continue;
    // "pid (comm) state ppid ...": comm may hold spaces and parentheses.
    const size_t close = line.rfind(')');
    if (close == std::string::npos) continue;
    std::istringstream rest(line.substr(close + 1));
    char state = 0;
    int parent = 0;
    rest >> state >> parent;
    if (parent == self) children.push_back(std::stoi(name));
  }
  closedir(proc);
  return children;
}

}  // namespace unthrottle::actors::testing
