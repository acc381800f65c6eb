#pragma once
// What the monitor knows about one run at one moment, aggregated from the run's `stats`,
// `episodes`, `eval_results` and `control` topics (RunState builds it; the dashboard, the
// health check and the tests read it). Plain data: nothing here talks to DDS.
//
// Values a role has not published (yet) are nullopt; numbers named *_per_s are per second of
// the monitor's clock over its last few readings.

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "common/role_name.h"

namespace unthrottle::monitor {

enum class Liveness {
  kUp,       // stats within the last lost_after_s seconds
  kLost,     // silent for longer; back to kUp with its next stats
  kStopped,  // silent after the run finished (final evaluation, Control STOP or cut seen)
  // Expected (config, or replay/learner/evaluator/one actor) but never heard from: kWaiting
  // while the monitor has watched for less than lost_after_s, then kMissing.
  kWaiting,
  kMissing,
};

const char* LivenessName(Liveness liveness);  // "up", "LOST", "stopped", "waiting", "missing"

struct RoleView {
  std::string sender;
  // The role the sender name names (common/role_name.h); nullopt for any other sender.
  std::optional<RoleName> role;
  Liveness liveness = Liveness::kMissing;
  double silent_s = 0;   // since its last stats arrived
  int times_lost = 0;    // went silent, or was replaced by a restarted process
  int incarnations = 0;  // processes seen under this name (a restart starts a new one)
  uint64_t stats_received = 0;
  // The latest value of each name in its Stats.values since it (re)started: a value one
  // message leaves out (the learner's losses in a second without updates) keeps its last.
  std::map<std::string, double> values;
};

struct ActorsView {
  int up = 0;
  int expected = 0;  // config's num_actors, or the actors seen when it is unknown
  // The sum over the actors that are up of each one's own steps_per_s: its steps over its
  // last stats interval (about 1 s), as it measured them. It follows a change of pace at
  // once; ProgressView::steps_per_s counts the same steps over a longer window.
  double steps_per_s = 0;
  uint64_t episodes = 0;  // episodes ended, summed over every actor's last stats
  // Updates between the policy each up actor acts with and the one the protocol calls for.
  std::optional<double> lag_min, lag_mean, lag_max;
};

struct ReplayView {
  std::optional<double> size, capacity, lead;
  std::optional<double> inserts_per_s;   // transitions inserted
  std::optional<double> samples_per_s;   // sample requests served (batches)
  std::optional<double> measured_ratio;  // updates served per transition, as the replay measures
  std::optional<double> target_ratio;    // replay.updates_per_step, when the config is known
};

struct LearnerView {
  std::optional<double> updates, total_updates, updates_per_s, wait_frac, weights_version;
  std::optional<double> critic_loss, actor_loss, alpha, alpha_loss;
};

// The learner's bypass diagnostics of one action dimension (learner/diagnostics.h).
struct DimensionView {
  int dim = 0;
  std::optional<double> sat_frac, mask_frac, w_mean, w_abs, into_wall_frac;
};

// Counters the roles publish about what their readers refused or missed.
struct IntegrityView {
  double rejected = 0;  // rejected, duplicate, stale, unexpected or malformed messages
  double gaps = 0;      // sequence numbers the run's readers never received
  // What the monitor's own best-effort readers dropped: the monitor's loss, not the run's.
  uint64_t monitor_dropped = 0;
};

// A liveness change, for the dashboard's list of recent ones.
struct EventView {
  double ago_s = 0;
  std::string sender;
  bool lost = false;  // false: back
  std::string reason;
};

struct CurvePoint {
  uint64_t env_step = 0;
  double value = 0;
  bool final = false;
};

// The progress rate's window, in seconds of the monitor's own clock.
inline constexpr double kProgressRateWindowS = 10;

struct ProgressView {
  // Environment steps collected: the replay's collected_total (the count total_steps bounds),
  // else the actors' summed actor_steps while no replay has reported.
  uint64_t env_steps = 0;
  std::optional<uint64_t> total_steps;  // the run's budget, when the config is known
  std::optional<double> fraction;       // of the budget (or of the learner's updates)
  // env_steps per second over the last kProgressRateWindowS of the monitor's readings of one
  // counter (the replay's, or the actors' sum before any replay stats; never a mix). In a
  // steady run it equals ActorsView::steps_per_s; after a change of pace it lags by up to the
  // window, and it falls to 0 while the replay stores nothing.
  std::optional<double> steps_per_s;
  std::optional<double> eta_s;      // at that rate
  std::optional<double> running_s;  // since the run started (its run_info.txt)
};

struct RunSnapshot {
  std::string run_id;
  std::string folder;  // the run folder, when the monitor found it
  bool config_known = false;
  bool finished = false;  // final evaluation, Control STOP or a suspending cut seen
  std::string finish_reason;
  double last_message_s = -1;  // since anything arrived from the run; -1: nothing yet
  // Writers of `stats` DDS matches now: live role participants as discovery sees them (a
  // killed process stays until its DDS lease expires).
  int matched_stats_writers = 0;

  // replay, learner, evaluator, actors by id, then others; missing ones included.
  std::vector<RoleView> roles;
  ActorsView actors;
  ReplayView replay;
  LearnerView learner;
  std::vector<DimensionView> bypass;
  std::optional<double> bypass_grad_ratio;
  IntegrityView integrity;
  std::vector<EventView> recent_events;  // the last few, oldest first

  uint64_t episodes_seen = 0;               // EpisodeSummary messages the monitor received
  std::vector<double> recent_returns;       // their train_return, oldest first
  std::string curve_metric;                 // "return", or the first metric of the results
  std::vector<CurvePoint> curve;            // by env_step
  std::map<std::string, double> last_eval;  // the latest result's metrics
  ProgressView progress;

  const RoleView* Role(const std::string& sender) const;
  // Every expected role up, or the run finished. A health check's answer.
  bool Healthy() const;
};

}  // namespace unthrottle::monitor
