#include "tools/cli/monitor_command.h"

#include <unistd.h>

#include <iostream>

namespace unthrottle::tools {

void AddMonitorOptions(CLI::App& command, MonitorOptions& options) {
  command.add_option("--run-id", options.run_ids,
                     "a run to watch (see its run_info.txt; repeatable)");
  command.add_option("--run-dir", options.run_dirs, "a run to watch, by its folder (repeatable)")
      ->check(CLI::ExistingDirectory);
  command.add_flag("--all", options.all,
                   "every run written to recently under the --runs-dir folders");
  command.add_option("--runs-dir", options.runs_dirs,
                     "where to look for run folders (repeatable; default: runs studies)");
  command
      .add_option("--active-within", options.active_within_s,
                  "--all: runs whose folder changed within this many seconds")
      ->capture_default_str();
  command.add_option("--profile", options.profile,
                     "DDS profile (default: the run's own, from its folder, else loopback)");
  command.add_option("--peer", options.peers, "unicast peer host[:port], added to the run's own");
  command.add_option("--domain", options.domain_id,
                     "DDS domain id (default: the run's own, else 0)");
  command.add_flag("--json", options.json, "one JSON object per received message, no dashboard");
  command.add_flag("--once", options.once,
                   "collect for --wait seconds, print one snapshot and exit: status 0 if every "
                   "role is up, 3 if one is missing or lost");
  command.add_option("--wait", options.wait_s, "--once: how long to collect stats first")
      ->capture_default_str();
  command.add_option("--refresh", options.refresh_s, "seconds between redraws")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  command
      .add_option("--lost-after", options.lost_after_s,
                  "a role silent this many seconds is shown lost (stats come at ~1 Hz)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  command.add_option("--duration", options.duration_s, "stop after this many seconds (0: never)")
      ->capture_default_str();
}

int RunMonitorCommand(const MonitorOptions& options, const std::atomic<bool>& interrupt) {
  return monitor::RunMonitor(options, std::cout, isatty(STDOUT_FILENO) != 0, interrupt);
}

}  // namespace unthrottle::tools
