#include "deploy/evaluator_service.h"

#include <spdlog/fmt/fmt.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <stdexcept>
#include <thread>

#include "actors/env.h"
#include "common/discovery_wait.h"
#include "common/role_name.h"
#include "common/seconds.h"
#include "deploy/curve_file.h"
#include "proto/unthrottle/stats_keys.h"
#include "proto/wire/topics.h"

namespace unthrottle::deploy {
namespace {
using Clock = std::chrono::steady_clock;
}  // namespace

EvaluatorService::EvaluatorService(const RoleContext& context, EvaluatorServiceOptions options)
    : context_(context),
      reader_timeout_(options.reader_timeout),
      snapshots_(context.participant, wire::kEvalSnapshotsTopic),
      control_(context.participant, wire::kControlTopic),
      results_(context.participant, wire::kEvalResultsTopic),
      stats_(context.participant, wire::kStatsTopic),
      curve_path_(context.run_dir / "curve.csv") {
  // Fail at start-up, not at the first evaluation, when the environment or the timeout is bad.
  actors::MakeEnv(context.config.env());
  if (reader_timeout_ <= Clock::duration::zero())
    throw std::invalid_argument(fmt::format("evaluator: reader_timeout must be positive (got {} s)",
                                            Seconds(reader_timeout_)));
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
    if (context_.stop || StopCommanded()) return;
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
      if (!AwaitResultReaders()) return;
      results_.Publish(result);
      if (result.final()) PublishStats();
    }
    if (Clock::now() - last_stats > std::chrono::seconds(1)) {
      PublishStats();
      last_stats = Clock::now();
    }
  }
}

bool EvaluatorService::StopCommanded() {
  while (auto command = control_.Poll()) {
    const auto kind = command->message.command();
    if (kind == msg::Control::COMMAND_STOP || kind == msg::Control::COMMAND_CUT) {
      PublishStats();
      return true;
    }
  }
  return false;
}

bool EvaluatorService::AwaitResultReaders() {
  // Its stats go on each second: the launcher takes an evaluator whose stats stop for hung.
  const DiscoveryWait::Spec readers{
      RoleName::Evaluator().str(), "the launcher's and the learner's readers",
      wire::kEvalResultsTopic.name, reader_timeout_, "are the launcher and the learner running?"};
  Clock::time_point last_stats = Clock::now();
  return WaitUntil(readers, [&] {
    if (results_.MatchedReaders() >= kResultReaders) return WaitStep::kCame;
    if (context_.stop || StopCommanded()) return WaitStep::kStopped;
    if (Clock::now() - last_stats > std::chrono::seconds(1)) {
      PublishStats();
      last_stats = Clock::now();
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    return WaitStep::kWaiting;
  });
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
