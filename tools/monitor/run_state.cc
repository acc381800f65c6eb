#include "tools/monitor/run_state.h"

#include <algorithm>
#include <cstdio>
#include <iterator>
#include <set>
#include <tuple>

#include "common/role_name.h"
#include "common/seconds.h"
#include "proto/unthrottle/stats_keys.h"

namespace unthrottle::monitor {
namespace {

// Rates over this much of the recent past: long enough to smooth a 1 Hz heartbeat, short
// enough to follow a change of pace. The progress rate's window (run_snapshot.h).
constexpr double kRateWindowS = 5;
constexpr double kProgressWindowS = kProgressRateWindowS;
constexpr size_t kRecentReturns = 60;
constexpr size_t kRecentEvents = 5;

// The replay's counters that the monitor turns into rates (inserts/s, samples/s).
constexpr const char* kReplayCounters[] = {stats::kInsertedTotal, stats::kServed};

// Stats values (actors/, replay/, learner/) that count refused messages, and lost ones.
const std::set<std::string>& RejectedCounters() {
  static const auto* names = new std::set<std::string>(std::begin(stats::kRejectionCounters),
                                                       std::end(stats::kRejectionCounters));
  return *names;
}
const std::set<std::string>& GapCounters() {
  static const auto* names =
      new std::set<std::string>(std::begin(stats::kGapCounters), std::end(stats::kGapCounters));
  return *names;
}

std::optional<double> Value(const std::map<std::string, double>& values, const std::string& name) {
  const auto found = values.find(name);
  if (found == values.end()) return std::nullopt;
  return found->second;
}

// Sort key: replay, learner, evaluator, actors by id, then the rest by name.
std::tuple<int, uint32_t, std::string> RoleOrder(const std::string& sender) {
  const std::optional<RoleName> role = RoleName::Parse(sender);
  constexpr int kOthers = static_cast<int>(RoleKind::kActor) + 1;
  return {role ? static_cast<int>(role->kind()) : kOthers, role ? role->actor_id() : 0, sender};
}

bool IsKind(const std::string& sender, RoleKind kind) {
  const std::optional<RoleName> role = RoleName::Parse(sender);
  return role && role->kind() == kind;
}

// The run's integrity counters in one role's values.
void AddIntegrity(const RoleView& role, IntegrityView& integrity) {
  for (const auto& [name, value] : role.values) {
    if (RejectedCounters().count(name)) integrity.rejected += value;
    if (GapCounters().count(name)) integrity.gaps += value;
  }
}

// The actors' values (kActorSteps, kStepsPerS, kEpisodes, kPolicyLag), over the actors that
// are up; `expected`: the config's num_actors, when known.
void DecodeActors(const std::vector<RoleView>& roles, std::optional<int> expected,
                  ActorsView& actors) {
  double lag_sum = 0;
  int lag_count = 0;
  int actors_seen = 0;
  for (const RoleView& role : roles) {
    if (!role.role || !role.role->is_actor()) continue;
    if (role.stats_received > 0) ++actors_seen;
    actors.episodes += static_cast<uint64_t>(Value(role.values, stats::kEpisodes).value_or(0));
    if (role.liveness != Liveness::kUp) continue;
    ++actors.up;
    actors.steps_per_s += Value(role.values, stats::kStepsPerS).value_or(0);
    if (const auto lag = Value(role.values, stats::kPolicyLag)) {
      actors.lag_min = std::min(actors.lag_min.value_or(*lag), *lag);
      actors.lag_max = std::max(actors.lag_max.value_or(*lag), *lag);
      lag_sum += *lag;
      ++lag_count;
    }
  }
  if (lag_count > 0) actors.lag_mean = lag_sum / lag_count;
  actors.expected = expected.value_or(actors_seen);
}

// The replay's values (the rates come from the monitor's own readings).
void DecodeReplay(const RoleView& replay, ReplayView& view) {
  view.size = Value(replay.values, stats::kSize);
  view.capacity = Value(replay.values, stats::kCapacity);
  view.lead = Value(replay.values, stats::kLead);
  view.measured_ratio = Value(replay.values, stats::kMeasuredRatio);
}

// The learner's values and its per-dimension diagnostics ("<name>/<dim>").
void DecodeLearner(const RoleView& learner, RunSnapshot& snapshot) {
  const auto& values = learner.values;
  LearnerView& view = snapshot.learner;
  view.updates = Value(values, stats::kUpdates);
  view.total_updates = Value(values, stats::kTotalUpdates);
  if (learner.liveness == Liveness::kUp) view.updates_per_s = Value(values, stats::kUpdatesPerS);
  view.wait_frac = Value(values, stats::kWaitFrac);
  view.weights_version = Value(values, stats::kWeightsVersion);
  view.critic_loss = Value(values, stats::kCriticLoss);
  view.actor_loss = Value(values, stats::kActorLoss);
  view.alpha = Value(values, stats::kAlpha);
  view.alpha_loss = Value(values, stats::kAlphaLoss);
  snapshot.bypass_grad_ratio = Value(values, stats::kBypassGradRatio);
  // Per-dimension values are "<name>/<dim>".
  std::map<int, DimensionView> dims;
  const std::vector<std::pair<std::string, std::optional<double> DimensionView::*>> fields{
      {stats::kSatFrac, &DimensionView::sat_frac},
      {stats::kMaskFrac, &DimensionView::mask_frac},
      {stats::kWMean, &DimensionView::w_mean},
      {stats::kWAbs, &DimensionView::w_abs},
      {stats::kIntoWallFrac, &DimensionView::into_wall_frac}};
  for (const auto& [name, value] : values) {
    const size_t slash = name.find('/');
    if (slash == std::string::npos || slash + 1 == name.size() ||
        name.find_first_not_of("0123456789", slash + 1) != std::string::npos)
      continue;
    const std::string prefix = name.substr(0, slash);
    for (const auto& [field, member] : fields) {
      if (field != prefix) continue;
      const int dim = std::stoi(name.substr(slash + 1));
      DimensionView& view_dim = dims[dim];
      view_dim.dim = dim;
      view_dim.*member = value;
    }
  }
  for (auto& [dim, view_dim] : dims) snapshot.bypass.push_back(view_dim);
}

}  // namespace

RunState::RunState(std::string run_id, double lost_after_s, Clock::time_point started)
    : run_id_(std::move(run_id)),
      lost_after_s_(lost_after_s),
      started_(started),
      replay_steps_rate_(kProgressWindowS),
      actor_steps_rate_(kProgressWindowS) {}

void RunState::SetFolder(const RunFolder& folder) {
  config_ = folder.config;
  folder_ = folder.dir.string();
  if (folder.started) {
    run_started_ = Clock::now() - std::chrono::duration_cast<Clock::duration>(
                                      std::chrono::system_clock::now() - *folder.started);
  }
}

double RunState::SecondsSinceStart(Clock::time_point time) const {
  return Seconds(time - started_);
}

void RunState::Record(LivenessEvent event, Clock::time_point now) {
  history_.emplace_back(now, event);
  if (history_.size() > kRecentEvents) history_.pop_front();
  events_.push_back(std::move(event));
}

void RunState::MarkLost(const std::string& name, Sender& sender, std::string reason,
                        Clock::time_point now) {
  sender.lost = true;
  ++sender.times_lost;
  Record(LivenessEvent{name, /*lost=*/true, std::move(reason)}, now);
}

void RunState::OnStats(const std::string& name, uint64_t sequence, const msg::Stats& stats,
                       Clock::time_point now) {
  last_message_ = now;
  Sender& sender = senders_[name];
  if (sender.received == 0) {
    sender.incarnations = 1;
  } else if (sequence <= sender.last_sequence) {
    // A writer numbers from 1 and never repeats: this is another process under the old name.
    if (!sender.lost && !finished_) MarkLost(name, sender, "replaced by a new process", now);
    // A new process after the end: the run was resumed (`unthrottle run --resume`).
    finished_ = false;
    finish_reason_.clear();
    ++sender.incarnations;
    sender.values.clear();
    sender.rates.clear();
  }
  if (sender.lost) {
    sender.lost = false;
    Record(LivenessEvent{name, /*lost=*/false, "stats again"}, now);
  }
  for (const auto& [value_name, value] : stats.values()) sender.values[value_name] = value;
  sender.last_sequence = sequence;
  sender.last_seen = now;
  ++sender.received;
  actor_steps_.Note(name, stats);

  if (IsKind(name, RoleKind::kReplay)) {
    for (const char* counter : kReplayCounters) {
      const auto value = stats.values().find(counter);
      if (value == stats.values().end()) continue;
      sender.rates.try_emplace(counter, kRateWindowS)
          .first->second.Add(SecondsSinceStart(now), value->second);
    }
  }
  if (IsKind(name, RoleKind::kReplay))
    replay_steps_rate_.Add(SecondsSinceStart(now), static_cast<double>(EnvSteps()));
  if (IsActorName(name))
    actor_steps_rate_.Add(SecondsSinceStart(now), static_cast<double>(actor_steps_.total()));
}

void RunState::OnEpisode(const msg::EpisodeSummary& episode, Clock::time_point now) {
  last_message_ = now;
  ++episodes_seen_;
  actor_steps_.Note(episode);
  recent_returns_.push_back(episode.train_return());
  if (recent_returns_.size() > kRecentReturns) recent_returns_.pop_front();
}

void RunState::OnEvalResult(const msg::EvalResult& result, Clock::time_point now) {
  last_message_ = now;
  LoadCurve({result});
}

void RunState::LoadCurve(const std::vector<msg::EvalResult>& results) {
  for (const msg::EvalResult& result : results) {
    results_[result.env_step()] = result;
    if (result.final() && !finished_) {
      finished_ = true;
      finish_reason_ = "final evaluation in";
    }
  }
}

void RunState::OnControl(const msg::Control& control, Clock::time_point now) {
  last_message_ = now;
  if (finished_) return;
  if (control.command() == msg::Control::COMMAND_STOP) {
    finished_ = true;
    finish_reason_ = control.reason().empty() ? "stopped" : control.reason();
  }
  // The learner's cut ends every role of a suspended run. By name: the command is newer than
  // some builds of messages.proto.
  if (msg::Control::Command_Name(control.command()) == "COMMAND_CUT") {
    finished_ = true;
    finish_reason_ = "suspended, for unthrottle run --resume";
  }
}

void RunState::CheckLiveness(Clock::time_point now) {
  if (finished_) return;
  for (auto& [name, sender] : senders_) {
    if (sender.lost) continue;
    const double silent = Seconds(now - sender.last_seen);
    if (silent <= lost_after_s_) continue;
    char reason[64];
    std::snprintf(reason, sizeof(reason), "silent for %.1f s", silent);
    MarkLost(name, sender, reason, now);
  }
}

std::vector<LivenessEvent> RunState::TakeEvents() {
  std::vector<LivenessEvent> events;
  events.swap(events_);
  return events;
}

uint64_t RunState::EnvSteps() const {
  if (const auto replay = senders_.find(RoleName::Replay().str()); replay != senders_.end()) {
    for (const char* counter : {stats::kCollectedTotal, stats::kInsertedTotal}) {
      const auto found = replay->second.values.find(counter);
      if (found != replay->second.values.end()) return static_cast<uint64_t>(found->second);
    }
  }
  return actor_steps_.total();
}

std::vector<std::string> RunState::ExpectedRoles() const {
  // Without the config: the actors seen, or at least one.
  const bool any_actor = std::any_of(senders_.begin(), senders_.end(),
                                     [](const auto& entry) { return IsActorName(entry.first); });
  const int actors = config_ ? config_->actor().num_actors() : any_actor ? 0 : 1;
  std::vector<std::string> expected;
  for (const RoleName& role : RunRoles(actors)) expected.push_back(role.str());
  return expected;
}

std::optional<double> RunState::RateOf(const std::string& name, const std::string& value) const {
  const auto sender = senders_.find(name);
  if (sender == senders_.end()) return std::nullopt;
  const auto rate = sender->second.rates.find(value);
  if (rate == sender->second.rates.end()) return std::nullopt;
  return rate->second.PerSecond();
}

RunSnapshot RunState::Snapshot(Clock::time_point now) const {
  RunSnapshot snapshot;
  snapshot.run_id = run_id_;
  snapshot.folder = folder_;
  snapshot.config_known = config_.has_value();
  snapshot.finished = finished_;
  snapshot.finish_reason = finish_reason_;
  if (last_message_) snapshot.last_message_s = Seconds(now - *last_message_);

  for (const auto& [name, sender] : senders_) {
    RoleView role;
    role.sender = name;
    role.role = RoleName::Parse(name);
    role.silent_s = Seconds(now - sender.last_seen);
    if (role.silent_s <= lost_after_s_)
      role.liveness = Liveness::kUp;
    else
      role.liveness = finished_ ? Liveness::kStopped : Liveness::kLost;
    role.times_lost = sender.times_lost;
    role.incarnations = sender.incarnations;
    role.stats_received = sender.received;
    role.values = sender.values;
    snapshot.roles.push_back(std::move(role));
  }
  for (const std::string& name : ExpectedRoles()) {
    if (senders_.count(name)) continue;
    RoleView role;
    role.sender = name;
    role.role = RoleName::Parse(name);
    if (finished_)
      role.liveness = Liveness::kStopped;
    else if (Seconds(now - started_) < lost_after_s_)
      role.liveness = Liveness::kWaiting;
    else
      role.liveness = Liveness::kMissing;
    snapshot.roles.push_back(std::move(role));
  }
  std::sort(snapshot.roles.begin(), snapshot.roles.end(), [](const RoleView& a, const RoleView& b) {
    return RoleOrder(a.sender) < RoleOrder(b.sender);
  });

  for (const RoleView& role : snapshot.roles) AddIntegrity(role, snapshot.integrity);
  DecodeActors(snapshot.roles,
               config_ ? std::optional<int>(config_->actor().num_actors()) : std::nullopt,
               snapshot.actors);
  snapshot.integrity.monitor_dropped = monitor_dropped_;
  snapshot.matched_stats_writers = matched_stats_writers_;
  for (const auto& [time, event] : history_) {
    snapshot.recent_events.push_back(
        EventView{Seconds(now - time), event.sender, event.lost, event.reason});
  }

  if (const RoleView* replay = snapshot.Role("replay"); replay && replay->stats_received > 0) {
    ReplayView& view = snapshot.replay;
    DecodeReplay(*replay, view);
    if (replay->liveness == Liveness::kUp) {
      view.inserts_per_s = RateOf("replay", stats::kInsertedTotal);
      view.samples_per_s = RateOf("replay", stats::kServed);
    }
  }
  if (config_) snapshot.replay.target_ratio = config_->replay().updates_per_step();

  if (const RoleView* learner = snapshot.Role("learner"); learner && learner->stats_received > 0)
    DecodeLearner(*learner, snapshot);

  snapshot.episodes_seen = episodes_seen_;
  snapshot.recent_returns.assign(recent_returns_.begin(), recent_returns_.end());
  for (const auto& [step, result] : results_) {
    if (snapshot.curve_metric.empty()) {
      if (result.metrics().count("return"))
        snapshot.curve_metric = "return";
      else if (!result.metrics().empty())
        snapshot.curve_metric =
            std::min_element(result.metrics().begin(), result.metrics().end(),
                             [](const auto& a, const auto& b) { return a.first < b.first; })
                ->first;
    }
    const auto value = result.metrics().find(snapshot.curve_metric);
    if (value == result.metrics().end()) continue;
    snapshot.curve.push_back(CurvePoint{step, value->second, result.final()});
  }
  if (!results_.empty()) {
    const auto& metrics = results_.rbegin()->second.metrics();
    snapshot.last_eval.insert(metrics.begin(), metrics.end());
  }

  ProgressView& progress = snapshot.progress;
  if (run_started_) progress.running_s = Seconds(now - *run_started_);
  progress.env_steps = EnvSteps();
  if (config_) {
    progress.total_steps = static_cast<uint64_t>(config_->total_steps());
    if (finished_ && !results_.empty() && results_.rbegin()->second.final())
      progress.env_steps = std::max(progress.env_steps, *progress.total_steps);
    if (*progress.total_steps > 0)
      progress.fraction =
          std::min(1.0, static_cast<double>(progress.env_steps) / *progress.total_steps);
  } else if (snapshot.learner.updates && snapshot.learner.total_updates &&
             *snapshot.learner.total_updates > 0) {
    progress.fraction = std::min(1.0, *snapshot.learner.updates / *snapshot.learner.total_updates);
  }
  if (!finished_) {
    progress.steps_per_s = replay_steps_rate_.PerSecond();
    if (!progress.steps_per_s) progress.steps_per_s = actor_steps_rate_.PerSecond();
    if (progress.steps_per_s && *progress.steps_per_s > 0 && progress.total_steps &&
        *progress.total_steps >= progress.env_steps)
      progress.eta_s = (*progress.total_steps - progress.env_steps) / *progress.steps_per_s;
  }
  return snapshot;
}

}  // namespace unthrottle::monitor
