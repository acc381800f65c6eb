#include <google/protobuf/stubs/logging.h>
#include <spdlog/spdlog.h>

#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <utility>

#include "tests/fuzz/fuzz_target.h"

namespace unthrottle::fuzz {
namespace {

std::mutex g_handler_mutex;
FailureHandler g_handler;

}  // namespace

const std::vector<Target>& Targets() {
  static const std::vector<Target> targets{
      {"envelope", FuzzEnvelope},
      {"transition_batch", FuzzTransitionBatch},
      {"sample_requests", FuzzSampleRequests},
      {"sample_batch", FuzzSampleBatch},
      {"policy_weights", FuzzPolicyWeights},
      {"eval_snapshot", FuzzEvalSnapshot},
      {"messages", FuzzMessages},
      {"run_config", FuzzRunConfig},
      {"replay_snapshot", FuzzReplaySnapshot},
  };
  return targets;
}

const Target* FindTarget(const std::string& name) {
  for (const Target& target : Targets())
    if (name == target.name) return &target;
  return nullptr;
}

void QuietLibraries() {
  google::protobuf::SetLogHandler(nullptr);
  spdlog::set_level(spdlog::level::off);
}

void SetFailureHandler(FailureHandler handler) {
  std::lock_guard<std::mutex> lock(g_handler_mutex);
  g_handler = std::move(handler);
}

void Fail(const std::string& what) {
  FailureHandler handler;
  {
    std::lock_guard<std::mutex> lock(g_handler_mutex);
    handler = g_handler;
  }
  if (handler) handler(what);
  std::fprintf(stderr, "fuzz check failed: %s\n", what.c_str());
  std::abort();
}

}  // namespace unthrottle::fuzz
