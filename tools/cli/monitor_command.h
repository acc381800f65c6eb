#pragma once
// `unthrottle monitor --run-id ID`: joins a run's DDS domain (its discovery tag and
// partition come from the run id) and prints what the roles publish, one JSON object per
// line: {"topic": ..., "sender": ..., "message": {...}}.

#include <CLI/CLI.hpp>

#include <atomic>
#include <string>
#include <vector>

namespace unthrottle::tools {

struct MonitorOptions {
  std::string run_id;
  std::string profile = "loopback";
  std::vector<std::string> peers;
  int domain_id = 0;
  double duration_s = 0;  // 0: until interrupted
};

void AddMonitorOptions(CLI::App& command, MonitorOptions& options);
int RunMonitorCommand(const MonitorOptions& options, const std::atomic<bool>& interrupt);

}  // namespace unthrottle::tools
