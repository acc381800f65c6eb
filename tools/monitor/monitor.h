#pragma once
// `unthrottle monitor`: watches one or more runs over DDS and shows them as a live dashboard
// redrawn in place, as JSON lines (--json), or as one snapshot with a health verdict (--once).
//
// Which runs: each --run-id, each --run-dir, and with --all every run folder under the
// --runs-dir folders that a launcher wrote to within --active-within seconds (rescanned every
// few seconds, so runs started later join too). Runs are isolated from each other down to
// DDS discovery (run_discovery.h says why that means finding run ids on disk); the monitor
// joins each run's own domain with one participant per run.
//
// How to reach a run: its folder's config.txtpb gives the DDS profile, peers and domain;
// --profile and --domain replace those, --peer adds to them (a monitor on another host).
// Without a folder: "loopback", domain 0, the --peer list.

#include <atomic>
#include <functional>
#include <memory>
#include <ostream>
#include <string>
#include <vector>

#include "tools/monitor/run_discovery.h"
#include "tools/monitor/run_snapshot.h"
#include "tools/monitor/run_watcher.h"

namespace unthrottle::monitor {

struct MonitorOptions {
  std::vector<std::string> run_ids;
  std::vector<std::string> run_dirs;
  bool all = false;
  // Where --all (and a bare --run-id, for its config) looks for run folders.
  std::vector<std::string> runs_dirs{"runs", "studies"};
  double active_within_s = 120;
  std::string profile;  // empty: the run's own
  std::vector<std::string> peers;
  int domain_id = -1;  // negative: the run's own
  bool json = false;
  bool once = false;
  // --once: collects this long (stats come once a second; rates need two) unless every
  // expected role of every run has reported twice sooner.
  double wait_s = 4;
  double refresh_s = 1;
  double lost_after_s = 3;
  double duration_s = 0;  // 0: until interrupted
  // Runs joined at most (each is a DDS domain of this process).
  size_t max_runs = 32;
};

// RunMonitor's exit statuses.
inline constexpr int kMonitorHealthy = 0;
// --once: a role missing or lost, or no run to watch.
inline constexpr int kMonitorUnhealthy = 3;

// Every message taken, with the run it came from (the --json stream).
using RunMessageSink = std::function<void(const std::string& run_id, const std::string& topic,
                                          const std::string& sender, uint64_t sequence,
                                          const google::protobuf::Message& message)>;

// The runs being watched, joined as they are found.
class Monitor {
 public:
  // Throws std::invalid_argument when the options name no run and --all is off.
  Monitor(MonitorOptions options, Clock::time_point started);

  // Joins what the options name (once) and, with --all, runs newly found in the folders
  // (every few seconds). Throws WireError or std::runtime_error naming a run that cannot be
  // joined; --all skips those after a warning on `warnings`.
  void Refresh(Clock::time_point now, std::ostream& warnings);
  // Takes what arrived for every run; `sink` receives each message with its run id.
  void Poll(Clock::time_point now, const RunMessageSink& sink);
  std::vector<std::pair<std::string, LivenessEvent>> TakeEvents();
  std::vector<RunSnapshot> Snapshots(Clock::time_point now) const;
  // Every expected role of every run has reported at least twice (--once can stop waiting).
  bool Settled(Clock::time_point now) const;

 private:
  void Join(const std::string& run_id, const std::optional<RunFolder>& folder);
  wire::ParticipantOptions ParticipantFor(const std::string& run_id,
                                          const std::optional<RunFolder>& folder) const;

  MonitorOptions options_;
  Clock::time_point started_;
  bool named_joined_ = false;
  std::optional<Clock::time_point> last_scan_;
  std::vector<std::unique_ptr<RunWatcher>> watchers_;
  std::vector<std::string> skipped_;  // run ids --all could not join, warned once
};

// Runs the monitor, writing to `out` (`terminal`: redraw in place, with colour unless
// $NO_COLOR is set). Returns when `interrupt` is set, after `duration_s`, or with --once after
// the snapshot; returns kMonitorHealthy, or kMonitorUnhealthy for an unhealthy --once. Throws
// as Monitor does.
int RunMonitor(const MonitorOptions& options, std::ostream& out, bool terminal,
               const std::atomic<bool>& interrupt);

}  // namespace unthrottle::monitor
