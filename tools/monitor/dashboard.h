#pragma once
// The monitor's text: a dashboard of each run's snapshot, and the ANSI framing that redraws
// it in place on a terminal (no curses: cursor home, clear to end of line and of screen).

#include <string>
#include <vector>

#include "tools/monitor/run_snapshot.h"

namespace unthrottle::monitor {

struct DashboardStyle {
  bool color = false;  // ANSI colours: up green, lost and missing red, stopped dim
};

// One run in full: progress, a row per role, actors' lag, integrity counters, losses, bypass
// diagnostics per action dimension, recent returns and the evaluation curve. Lines end in
// '\n'; at most about 110 columns.
std::string RenderRun(const RunSnapshot& run, const DashboardStyle& style);

// One line per run (state, progress, rate, roles up, latest evaluation), for --all.
std::string RenderSummary(const std::vector<RunSnapshot>& runs, const DashboardStyle& style);

// Every run in full when there are one or two, otherwise the summary; a header line first.
std::string RenderDashboard(const std::vector<RunSnapshot>& runs, const DashboardStyle& style);

// `text` framed to overwrite the previous frame: cursor home, each line cleared to its end,
// the rest of the screen cleared. `first`: clear the whole screen first.
std::string InPlaceFrame(const std::string& text, bool first);

}  // namespace unthrottle::monitor
