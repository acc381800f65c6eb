#include "deploy/evaluator_service.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <functional>
#include <thread>

#include "actors/env.h"
#include "common/role_name.h"
#include "common/seconds.h"
#include "deploy/curve_file.h"
#include "proto/unthrottle/stats_keys.h"
#include "proto/wire/topics.h"

namespace unthrottle::deploy {
namespace {

using Clock = std::chrono::steady_clock;

// A reader that matches after a volatile publish misses it: the launcher's result reader
// must be there before the first result goes out.
void WaitForReaders(const wire::Publisher<msg::EvalResult>& publisher, int readers,
                    const std::atomic<bool>& stop, const std::function<void()>& every_second) {
  const auto started = Clock::now();
  auto last_warning = started;
  auto last_tick = started;
  while (publisher.MatchedReaders() < readers && !stop) {
    if (Clock::now() - last_tick > std::chrono::seconds(1)) {
      every_second();
      last_tick = Clock::now();
    }
    if (Clock::now() - last_warning > std::chrono::seconds(5)) {
      spdlog::warn("evaluator: still waiting for the readers of eval_results: {} of {}",
                   publisher.MatchedReaders(), readers);
      last_warning = Clock::now();
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

}  // namespace

EvaluatorService::EvaluatorService(const RoleContext& context, EvaluatorServiceOptions options)
    : context_(context),
      snapshots_(context.participant, wire::kEvalSnapshotsTopic),
      control_(context.participant, wire::kControlTopic),
      results_(context.participant, wire::kEvalResultsTopic),
      stats_(context.participant, wire::kStatsTopic),
      curve_path_(context.run_dir / "curve.csv") {
  // Fail at start-up, not at the first evaluation, when the environment is unknown.
  actors::MakeEnv(context.config.env());
  if (!options.restore) {
    curve_.emplace(curve_path_);
    return;
  }
  Curve curve = ReadCurve(curve_path_);
  curve_.emplace(curve_path_, std::move(curve.columns));
  for (msg::EvalResult& row : curve.rows)
    evaluated_[{row.env_step(), row.final()}] = std::move(row);
  spdlog::info("evaluator: continuing the curve {} after {} evaluations", curve_path_.string(),
               evaluated_.size());
}

void EvaluatorService::Run() {
  auto last_stats = Clock::now();
  for (;;) {
    if (context_.stop) return;
    while (auto command = control_.Poll()) {
      const auto kind = command->message.command();
      if (kind == msg::Control::COMMAND_STOP || kind == msg::Control::COMMAND_CUT) {
        PublishStats();
        return;
      }
    }
    if (auto snapshot = snapshots_.Take(std::chrono::milliseconds(50))) {
      const auto key = std::make_pair(snapshot->message.env_step(), snapshot->message.final());
      const auto done = evaluated_.find(key);
      msg::EvalResult result;
      if (done != evaluated_.end()) {
        result = done->second;
        ++repeats_;
      } else {
        try {
          result = Evaluate(snapshot->message);
        } catch (const std::invalid_argument& error) {
          // A snapshot that cannot be evaluated gets no result; the evaluator stays up for
          // the ones that can.
          ++rejected_;
          spdlog::error("evaluator: snapshot of step {} from {} rejected: {}",
                        snapshot->message.env_step(), snapshot->sender, error.what());
          continue;
        }
        curve_->Append(result);
        evaluated_[key] = result;
      }
      WaitForReaders(results_, kResultReaders, context_.stop, [this] { PublishStats(); });
      results_.Publish(result);
      if (result.final()) PublishStats();
    }
    if (Clock::now() - last_stats > std::chrono::seconds(1)) {
      PublishStats();
      last_stats = Clock::now();
    }
  }
}

msg::EvalResult EvaluatorService::Evaluate(const msg::EvalSnapshot& snapshot) {
  const auto started = Clock::now();
  msg::EvalResult result = EvaluateSnapshot(context_.config.env(), snapshot);
  ++evaluations_;
  last_eval_seconds_ = Seconds(Clock::now() - started);
  spdlog::debug("evaluator: step {} return {}", snapshot.env_step(),
                result.metrics().count("return") ? result.metrics().at("return") : 0.0);
  return result;
}

void EvaluatorService::PublishStats() {
  msg::Stats stats;
  stats.set_role(RoleName::Evaluator().str());
  (*stats.mutable_values())[stats::kEvaluations] = static_cast<double>(evaluations_);
  (*stats.mutable_values())[stats::kLastEvalS] = last_eval_seconds_;
  (*stats.mutable_values())["repeated_snapshots"] = static_cast<double>(repeats_);
  (*stats.mutable_values())["rejected_snapshots"] = static_cast<double>(rejected_);
  stats_.Publish(stats);
}

}  // namespace unthrottle::deploy
