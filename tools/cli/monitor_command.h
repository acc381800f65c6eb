#pragma once
// `unthrottle monitor`: the command line of the monitor (tools/monitor/monitor.h says what it
// does and how it finds and joins runs).
//
//   unthrottle monitor --run-id ID            live dashboard, redrawn in place
//   unthrottle monitor --run-dir runs/ID      the same, the run named by its folder
//   unthrottle monitor --all [--runs-dir DIR] every active run under DIR (default runs, studies)
//   ... --json                                one JSON object per received message
//   ... --once                                one snapshot; exit status 3 if a role is missing

#include <CLI/CLI.hpp>
#include <atomic>

#include "tools/monitor/monitor.h"

namespace unthrottle::tools {

using MonitorOptions = monitor::MonitorOptions;

void AddMonitorOptions(CLI::App& command, MonitorOptions& options);
// Writes to standard output; redraws in place when it is a terminal.
int RunMonitorCommand(const MonitorOptions& options, const std::atomic<bool>& interrupt);

}  // namespace unthrottle::tools
