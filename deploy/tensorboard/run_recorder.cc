#include "deploy/tensorboard/run_recorder.h"

#include <spdlog/spdlog.h>

#include <algorithm>

#include "proto/unthrottle/stats_keys.h"

namespace unthrottle::tb {
namespace {

double ValueOr(const msg::Stats& stats, const std::string& key, double otherwise) {
  const auto found = stats.values().find(key);
  return found == stats.values().end() ? otherwise : found->second;
}

// Stats and metrics are protobuf maps, whose order is not stable.
void SortByTag(std::vector<Scalar>& scalars) {
  std::sort(scalars.begin(), scalars.end(),
            [](const Scalar& a, const Scalar& b) { return a.tag < b.tag; });
}

}  // namespace

ScalarEvent ScalarMapper::Map(const std::string& sender, const msg::Stats& stats) {
  ScalarEvent event;
  for (const auto& [key, value] : stats.values())
    event.scalars.push_back({sender + "/" + key, value});
  SortByTag(event.scalars);
  if (sender == "learner") {
    event.step = static_cast<int64_t>(ValueOr(stats, stats::kEnvSteps, 0));
  } else if (sender == "replay") {
    const ReplayReading reading{stats.wall_time_s(), ValueOr(stats, stats::kInsertedTotal, 0),
                                ValueOr(stats, stats::kServed, 0),
                                ValueOr(stats, stats::kCollectedTotal, 0)};
    event.step = static_cast<int64_t>(reading.collected);
    // A restarted replay counts from its snapshot: a rate only where every counter grew or
    // stayed over a positive time.
    if (last_replay_) {
      const ReplayReading& last = *last_replay_;
      const double span = reading.wall_time_s - last.wall_time_s;
      if (span > 0 && reading.inserted >= last.inserted && reading.served >= last.served &&
          reading.collected >= last.collected) {
        event.scalars.push_back(
            {"replay/collected_per_s", (reading.collected - last.collected) / span});
        event.scalars.push_back(
            {"replay/inserted_per_s", (reading.inserted - last.inserted) / span});
        event.scalars.push_back({"replay/served_per_s", (reading.served - last.served) / span});
      }
    }
    last_replay_ = reading;
  } else {
    actor_steps_.Note(sender, stats);
    event.step = static_cast<int64_t>(actor_steps_.total());
  }
  return event;
}

ScalarEvent ScalarMapper::Map(const msg::EpisodeSummary& episode) {
  actor_steps_.Note(episode);
  ScalarEvent event;
  event.step = static_cast<int64_t>(actor_steps_.total());
  event.scalars = {{"episode/length", static_cast<double>(episode.length())},
                   {"episode/score", episode.score()},
                   {"episode/train_return", episode.train_return()}};
  return event;
}

ScalarEvent ScalarMapper::Map(const msg::EvalResult& result) {
  ScalarEvent event;
  event.step = static_cast<int64_t>(result.env_step());
  for (const auto& [name, value] : result.metrics())
    event.scalars.push_back({"eval/" + name, value});
  SortByTag(event.scalars);
  return event;
}

RunRecorder::RunRecorder(const config::RunConfig& config, const std::filesystem::path& run_dir) {
  if (!config.log().tensorboard()) return;
  writer_.emplace(run_dir / "tb");
  spdlog::info("launcher: TensorBoard scalars in {} ({})", writer_->path().string(),
               writer_->opened());
}

RunRecorder::~RunRecorder() { Flush(); }

void RunRecorder::Record(const std::string& sender, const msg::Stats& stats) {
  if (writer_) Write(mapper_.Map(sender, stats));
}

void RunRecorder::Record(const msg::EpisodeSummary& episode) {
  if (writer_) Write(mapper_.Map(episode));
}

void RunRecorder::Record(const msg::EvalResult& result) {
  if (writer_) Write(mapper_.Map(result));
}

void RunRecorder::Write(const ScalarEvent& event) { writer_->Write(event.step, event.scalars); }

void RunRecorder::Flush() {
  if (!writer_) return;
  try {
    writer_->Flush();
  } catch (const std::runtime_error& error) {
    spdlog::error("launcher: {}; no more TensorBoard scalars for this run", error.what());
    writer_.reset();
  }
}

}  // namespace unthrottle::tb
