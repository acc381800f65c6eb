#include "tools/monitor/dashboard.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "proto/unthrottle/stats_keys.h"
#include "tools/monitor/sparkline.h"

namespace unthrottle::monitor {
namespace {

constexpr size_t kProgressBarWidth = 30;
constexpr size_t kSparklineWidth = 40;
constexpr size_t kRecentMean = 20;  // episodes averaged for "mean"

std::string Printf(const char* format, double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), format, value);
  return buffer;
}

// "-" for what is unknown.
std::string Number(const std::optional<double>& value, const char* format = "%.0f") {
  return value ? Printf(format, *value) : "-";
}

// Losses and alpha span orders of magnitude: four significant digits.
std::string Significant(const std::optional<double>& value) { return Number(value, "%.4g"); }

std::string Duration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "-";
  const long total = std::lround(seconds);
  char buffer[32];
  if (total >= 3600)
    std::snprintf(buffer, sizeof(buffer), "%ld:%02ld:%02ld", total / 3600, total / 60 % 60,
                  total % 60);
  else
    std::snprintf(buffer, sizeof(buffer), "%ld:%02ld", total / 60, total % 60);
  return buffer;
}

std::string Pad(const std::string& text, size_t width) {
  // Columns, not bytes: UTF-8 continuation bytes take none.
  size_t columns = 0;
  for (unsigned char c : text)
    if ((c & 0xC0) != 0x80) ++columns;
  return columns >= width ? text + " " : text + std::string(width - columns, ' ');
}

class Painter {
 public:
  explicit Painter(const DashboardStyle& style) : color_(style.color) {}
  std::string Liveness(monitor::Liveness liveness, size_t width) const {
    const std::string text = Pad(LivenessName(liveness), width);
    switch (liveness) {
      case Liveness::kUp:
        return Wrap("\033[32m", text);
      case Liveness::kLost:
      case Liveness::kMissing:
        return Wrap("\033[1;31m", text);
      case Liveness::kStopped:
      case Liveness::kWaiting:
        return Wrap("\033[2m", text);
    }
    return text;
  }
  std::string Bold(const std::string& text) const { return Wrap("\033[1m", text); }
  std::string Warn(const std::string& text) const { return Wrap("\033[1;31m", text); }

 private:
  std::string Wrap(const char* code, const std::string& text) const {
    return color_ ? code + text + "\033[0m" : text;
  }
  bool color_;
};

std::string RunStateText(const RunSnapshot& run) {
  if (run.finished) return "finished (" + run.finish_reason + ")";
  if (run.last_message_s < 0) return "waiting for the run";
  return "running";
}

std::string ProgressLine(const RunSnapshot& run) {
  const ProgressView& progress = run.progress;
  std::ostringstream line;
  line << "progress  ";
  if (progress.fraction) {
    const size_t filled =
        static_cast<size_t>(std::floor(*progress.fraction * kProgressBarWidth + 1e-9));
    line << "[" << std::string(filled, '#') << std::string(kProgressBarWidth - filled, '-') << "] "
         << Printf("%5.1f%%", *progress.fraction * 100) << "  ";
  }
  line << progress.env_steps;
  if (progress.total_steps) line << " / " << *progress.total_steps;
  line << " steps";
  if (!progress.total_steps && progress.fraction) line << " (progress by learner updates)";
  if (progress.steps_per_s)
    line << "   " << Number(progress.steps_per_s)
         << Printf(" steps/s (last %.0f s)", kProgressRateWindowS);
  if (progress.eta_s) line << "   ~" << Duration(*progress.eta_s) << " left";
  if (progress.running_s) line << "   running " << Duration(*progress.running_s);
  return line.str();
}

std::optional<double> Get(const RoleView& role, const std::string& name) {
  const auto found = role.values.find(name);
  if (found == role.values.end()) return std::nullopt;
  return found->second;
}

std::string RoleDetails(const RunSnapshot& run, const RoleView& role) {
  if (role.stats_received == 0) return "";
  std::ostringstream details;
  const bool up = role.liveness == Liveness::kUp;
  if (!role.role) {
    details << role.values.size() << " values";
  } else {
    switch (role.role->kind()) {
      case RoleKind::kReplay: {
        const ReplayView& replay = run.replay;
        if (up) {
          details << Pad(Number(replay.inserts_per_s) + " inserts/s", 16)
                  << Pad(Number(replay.samples_per_s) + " samples/s", 16);
        }
        details << "size " << Number(replay.size) << "/" << Number(replay.capacity) << "  ratio "
                << Number(replay.measured_ratio, "%.3f");
        if (replay.target_ratio)
          details << " (target " << Number(replay.target_ratio, "%.3f") << ")";
        details << "  lead " << Number(replay.lead, "%.0f");
        break;
      }
      case RoleKind::kLearner: {
        const LearnerView& learner = run.learner;
        if (up) details << Pad(Number(learner.updates_per_s) + " updates/s", 16);
        details << "updates " << Number(learner.updates) << "/" << Number(learner.total_updates)
                << "  weights v" << Number(learner.weights_version);
        if (learner.wait_frac && up)
          details << "  waiting " << Number(*learner.wait_frac * 100, "%.0f") << "%";
        break;
      }
      case RoleKind::kEvaluator:
        details << Pad(Number(Get(role, stats::kEvaluations)) + " evaluations", 16) << "last took "
                << Number(Get(role, stats::kLastEvalS), "%.3g") << " s";
        break;
      case RoleKind::kActor:
        if (up) details << Pad(Number(Get(role, stats::kStepsPerS)) + " steps/s", 16);
        details << "steps " << Number(Get(role, stats::kActorSteps)) << "  policy v"
                << Number(Get(role, stats::kPolicyVersion)) << "  lag "
                << Number(Get(role, stats::kPolicyLag)) << "  episodes "
                << Number(Get(role, stats::kEpisodes));
        break;
    }
  }
  if (role.times_lost > 0) {
    details << "  (lost " << role.times_lost << "x";
    if (role.incarnations > 1) details << ", " << role.incarnations - 1 << " restart(s)";
    details << ")";
  }
  return details.str();
}

std::string LagLine(const ActorsView& actors) {
  std::ostringstream line;
  line << "actors    " << actors.up << "/" << actors.expected << " up   "
       << Number(actors.steps_per_s) << " steps/s (last 1 s)   " << actors.episodes
       << " episodes   policy lag";
  if (actors.lag_min)
    line << " min " << Number(actors.lag_min) << "  mean " << Number(actors.lag_mean, "%.1f")
         << "  max " << Number(actors.lag_max);
  else
    line << " -";
  return line.str();
}

void BypassLines(const RunSnapshot& run, std::ostringstream& out) {
  if (run.bypass.empty()) return;
  out << "bypass    " << Pad("dim", 5) << Pad("sat_frac", 10) << Pad("mask_frac", 11)
      << Pad("w_mean", 10) << Pad("|w|", 10) << "into_wall";
  if (run.bypass_grad_ratio) out << "   grad ratio " << Number(run.bypass_grad_ratio, "%.3f");
  out << "\n";
  for (const DimensionView& dim : run.bypass) {
    out << "          " << Pad(std::to_string(dim.dim), 5) << Pad(Number(dim.sat_frac, "%.3f"), 10)
        << Pad(Number(dim.mask_frac, "%.3f"), 11) << Pad(Number(dim.w_mean, "%.3f"), 10)
        << Pad(Number(dim.w_abs, "%.3f"), 10) << Number(dim.into_wall_frac, "%.3f") << "\n";
  }
}

std::string EpisodesLine(const RunSnapshot& run) {
  std::ostringstream line;
  line << "episodes  ";
  if (run.recent_returns.empty()) return line.str() + "none yet";
  const size_t count = std::min(kRecentMean, run.recent_returns.size());
  double sum = 0;
  for (size_t i = run.recent_returns.size() - count; i < run.recent_returns.size(); ++i)
    sum += run.recent_returns[i];
  line << Pad(Sparkline(run.recent_returns, kSparklineWidth), kSparklineWidth + 2) << "return last "
       << Number(run.recent_returns.back(), "%.2f") << "  mean of " << count << " "
       << Number(sum / count, "%.2f") << "  (" << run.episodes_seen << " seen)";
  return line.str();
}

std::string EvalLine(const RunSnapshot& run) {
  std::ostringstream line;
  line << "eval      ";
  if (run.curve.empty()) return line.str() + "no results yet";
  std::vector<double> values;
  for (const CurvePoint& point : run.curve) values.push_back(point.value);
  const CurvePoint& last = run.curve.back();
  line << Pad(Sparkline(values, kSparklineWidth), kSparklineWidth + 2) << run.curve_metric << " "
       << Number(last.value, "%.3f") << " @ " << last.env_step << (last.final ? " (final)" : "")
       << "  " << run.curve.size() << " points";
  int shown = 0;
  for (const auto& [name, value] : run.last_eval) {
    if (name == run.curve_metric || shown == 3) continue;
    line << "  " << name << " " << Number(value, "%.3g");
    ++shown;
  }
  return line.str();
}

std::string RolesUp(const RunSnapshot& run) {
  int up = 0, known = 0;
  for (const RoleView& role : run.roles) {
    if (!role.role) continue;
    ++known;
    if (role.liveness == Liveness::kUp) ++up;
  }
  return std::to_string(up) + "/" + std::to_string(known) + " up";
}

}  // namespace

std::string RenderRun(const RunSnapshot& run, const DashboardStyle& style) {
  const Painter paint(style);
  std::ostringstream out;
  out << paint.Bold("run " + run.run_id) << "   " << RunStateText(run);
  if (run.last_message_s >= 0)
    out << "   last message " << Printf("%.1f", run.last_message_s) << " s ago";
  out << "   " << run.matched_stats_writers << " stats writers matched\n";
  if (!run.folder.empty()) out << "folder    " << run.folder << "\n";
  out << ProgressLine(run) << "\n\n";
  out << Pad("role", 11) << Pad("state", 9) << Pad("silent", 8) << "details\n";
  for (const RoleView& role : run.roles) {
    const std::string silent =
        role.stats_received > 0 ? Printf("%.1f s", role.silent_s) : std::string("-");
    out << Pad(role.sender, 11) << paint.Liveness(role.liveness, 9) << Pad(silent, 8)
        << RoleDetails(run, role) << "\n";
  }
  out << "\n" << LagLine(run.actors) << "\n";
  const IntegrityView& integrity = run.integrity;
  const std::string counts =
      "rejected " + Number(integrity.rejected) + "   gaps " + Number(integrity.gaps);
  out << "integrity "
      << (integrity.rejected > 0 || integrity.gaps > 0 ? paint.Warn(counts) : counts)
      << "   (monitor dropped " << integrity.monitor_dropped << ")\n";
  const LearnerView& learner = run.learner;
  out << "losses    critic " << Significant(learner.critic_loss) << "   actor "
      << Significant(learner.actor_loss) << "   alpha " << Significant(learner.alpha)
      << "   alpha loss " << Significant(learner.alpha_loss) << "\n";
  BypassLines(run, out);
  out << EpisodesLine(run) << "\n" << EvalLine(run) << "\n";
  for (size_t i = 0; i < run.recent_events.size(); ++i) {
    const EventView& event = run.recent_events[i];
    const std::string text = event.sender + (event.lost ? " lost (" : " back (") + event.reason +
                             ") " + Printf("%.0f", event.ago_s) + " s ago";
    out << (i == 0 ? "events    " : "          ") << (event.lost ? paint.Warn(text) : text) << "\n";
  }
  return out.str();
}

std::string RenderSummary(const std::vector<RunSnapshot>& runs, const DashboardStyle& style) {
  const Painter paint(style);
  std::ostringstream out;
  size_t id_width = 4;
  for (const RunSnapshot& run : runs) id_width = std::max(id_width, run.run_id.size() + 2);
  out << Pad("run", id_width) << Pad("state", 30) << Pad("progress", 10) << Pad("steps/s", 9)
      << Pad("roles", 10) << "latest evaluation\n";
  for (const RunSnapshot& run : runs) {
    const std::string state = RunStateText(run);
    out << Pad(run.run_id, id_width)
        << (run.Healthy() ? Pad(state, 30) : paint.Warn(Pad(state + ", unhealthy", 30)))
        << Pad(run.progress.fraction ? Printf("%.1f%%", *run.progress.fraction * 100) : "-", 10)
        << Pad(Number(run.progress.steps_per_s), 9) << Pad(RolesUp(run), 10);
    if (!run.curve.empty())
      out << run.curve_metric << " " << Number(run.curve.back().value, "%.3f") << " @ "
          << run.curve.back().env_step;
    out << "\n";
  }
  return out.str();
}

std::string RenderDashboard(const std::vector<RunSnapshot>& runs, const DashboardStyle& style) {
  std::ostringstream out;
  out << "unthrottle monitor: " << runs.size() << (runs.size() == 1 ? " run" : " runs")
      << "   (Ctrl-C to quit)\n\n";
  if (runs.empty()) return out.str() + "no runs found yet\n";
  if (runs.size() <= 2) {
    for (size_t i = 0; i < runs.size(); ++i)
      out << (i > 0 ? "\n" : "") << RenderRun(runs[i], style);
  } else {
    out << RenderSummary(runs, style) << "\n(one run in full: --run-id ID)\n";
  }
  return out.str();
}

std::string InPlaceFrame(const std::string& text, bool first) {
  std::string frame = first ? "\033[2J\033[H" : "\033[H";
  size_t start = 0;
  while (start < text.size()) {
    size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    frame.append(text, start, end - start);
    frame += "\033[K\n";
    start = end + 1;
  }
  frame += "\033[J";
  return frame;
}

}  // namespace unthrottle::monitor
