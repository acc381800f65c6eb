#pragma once
// Aggregates what one run publishes into a RunSnapshot, and decides which roles are up.
//
// Liveness comes from the stats heartbeat (every role publishes Stats about once a second): a
// role silent for longer than `lost_after_s` is lost, and is back with its next stats. A role
// restarted faster than that (the launcher restarts a killed actor within ~100 ms) is still
// seen: its new process is a new writer whose sequence numbers start again from 1, so a
// sequence number at or below the last one seen from that sender means the old process is
// gone. After the run's final evaluation, Control STOP or the learner's cut (a suspended run),
// silent roles are stopped, not lost; a new process after that means the run was resumed.
//
// Not thread-safe; the monitor's one thread feeds it. Times are the monitor's steady clock.

#include <chrono>
#include <cstdint>
#include <deque>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "common/actor_step_tally.h"
#include "tools/monitor/counter_rate.h"
#include "tools/monitor/run_discovery.h"
#include "tools/monitor/run_snapshot.h"
#include "unthrottle/config.pb.h"
#include "unthrottle/messages.pb.h"

namespace unthrottle::monitor {

using Clock = std::chrono::steady_clock;

// A role going from up to lost, or back.
struct LivenessEvent {
  std::string sender;
  bool lost = false;   // false: back
  std::string reason;  // "silent for 3.2 s", "replaced by a new process", "stats again"
};

class RunState {
 public:
  // `started`: the monitor's start (rates and silences are measured from it).
  RunState(std::string run_id, double lost_after_s, Clock::time_point started);

  // The run's folder: its resolved config (the step budget, the replay ratio's target, the
  // number of actors to expect) and when the run started.
  void SetFolder(const RunFolder& folder);

  void OnStats(const std::string& sender, uint64_t sequence, const msg::Stats& stats,
               Clock::time_point now);
  void OnEpisode(const msg::EpisodeSummary& episode, Clock::time_point now);
  void OnEvalResult(const msg::EvalResult& result, Clock::time_point now);
  void OnControl(const msg::Control& control, Clock::time_point now);
  // Results the run folder already holds (curve.csv, curve_file.h): the curve before the
  // monitor joined. Unlike messages, not a sign that the run is alive.
  void LoadCurve(const std::vector<msg::EvalResult>& results);
  // What the monitor's own readers have dropped so far, in total.
  void SetMonitorDropped(uint64_t dropped) { monitor_dropped_ = dropped; }
  // Writers DDS currently matches on `stats` (its own liveliness view of the run's roles).
  void SetMatchedStatsWriters(int writers) { matched_stats_writers_ = writers; }

  // Marks roles silent for longer than lost_after_s as lost (each once per silence).
  void CheckLiveness(Clock::time_point now);
  // The liveness changes since the last call, in the order they happened.
  std::vector<LivenessEvent> TakeEvents();

  RunSnapshot Snapshot(Clock::time_point now) const;
  const std::string& run_id() const { return run_id_; }

 private:
  struct Sender {
    // The latest value of every name this process has published: a value left out of one
    // message (the learner's losses in a second without updates) keeps its last one.
    std::map<std::string, double> values;
    uint64_t last_sequence = 0;
    Clock::time_point last_seen;
    uint64_t received = 0;
    int incarnations = 0;
    int times_lost = 0;
    bool lost = false;
    std::map<std::string, CounterRate> rates;  // by stats value name
  };

  double SecondsSinceStart(Clock::time_point time) const;
  void MarkLost(const std::string& name, Sender& sender, std::string reason, Clock::time_point now);
  void Record(LivenessEvent event, Clock::time_point now);
  // The steps collected: the replay's collected_total (inserted_total from a replay that does
  // not report it), else the actors' steps (ActorStepTally).
  uint64_t EnvSteps() const;
  std::vector<std::string> ExpectedRoles() const;
  std::optional<double> RateOf(const std::string& sender, const std::string& value) const;

  std::string run_id_;
  double lost_after_s_;
  Clock::time_point started_;
  std::optional<config::RunConfig> config_;
  std::string folder_;
  std::optional<Clock::time_point> run_started_;  // on this monitor's steady clock
  std::map<std::string, Sender> senders_;
  std::optional<Clock::time_point> last_message_;
  bool finished_ = false;
  std::string finish_reason_;
  uint64_t episodes_seen_ = 0;
  std::deque<double> recent_returns_;
  std::map<uint64_t, msg::EvalResult> results_;  // by env_step
  // The progress rate's two sources, each fed only with its own counter (a window that mixed
  // them would see the difference between them as steps): the replay's collected steps, and
  // the actors' summed steps for a run whose replay has not reported yet.
  CounterRate replay_steps_rate_;
  CounterRate actor_steps_rate_;
  ActorStepTally actor_steps_;
  uint64_t monitor_dropped_ = 0;
  int matched_stats_writers_ = 0;
  std::vector<LivenessEvent> events_;                                // not yet taken
  std::deque<std::pair<Clock::time_point, LivenessEvent>> history_;  // the last few
};

}  // namespace unthrottle::monitor
