#include "deploy/evaluator_service.h"

#include <spdlog/spdlog.h>

#include <chrono>
#include <thread>

#include "actors/evaluation.h"
#include "actors/policy/eigen_policy.h"
#include "proto/wire/topics.h"

namespace unthrottle::deploy {
namespace {

using Clock = std::chrono::steady_clock;

// A reader that matches after a volatile publish misses it: the launcher's result reader
// must be there before the first result goes out.
void WaitForReader(const wire::Publisher<msg::EvalResult>& publisher, const std::atomic<bool>& stop) {
  const auto started = Clock::now();
  auto last_warning = started;
  while (publisher.MatchedReaders() < 1 && !stop) {
    if (Clock::now() - last_warning > std::chrono::seconds(5)) {
      spdlog::warn("evaluator: still waiting for a reader of eval_results");
      last_warning = Clock::now();
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

}  // namespace

EvaluatorService::EvaluatorService(const RoleContext& context)
    : context_(context),
      snapshots_(context.participant, wire::kEvalSnapshotsTopic),
      control_(context.participant, wire::kControlTopic),
      results_(context.participant, wire::kEvalResultsTopic),
      stats_(context.participant, wire::kStatsTopic),
      curve_path_(context.run_dir / "curve.csv") {
  // Fail at start-up, not at the first evaluation, when the environment is unknown.
  actors::MakeEnv(context.config.env());
}

void EvaluatorService::Run() {
  auto last_stats = Clock::now();
  for (;;) {
    if (context_.stop) return;
    while (auto command = control_.Poll())
      if (command->message.command() == msg::Control::COMMAND_STOP) return;
    if (auto snapshot = snapshots_.Take(std::chrono::milliseconds(50))) {
      const msg::EvalResult result = Evaluate(snapshot->message);
      AppendToCurve(result);
      WaitForReader(results_, context_.stop);
      results_.Publish(result);
      if (result.final()) {
        PublishStats();
        return;
      }
    }
    if (Clock::now() - last_stats > std::chrono::seconds(1)) {
      PublishStats();
      last_stats = Clock::now();
    }
  }
}

msg::EvalResult EvaluatorService::Evaluate(const msg::EvalSnapshot& snapshot) {
  const auto started = Clock::now();
  actors::EigenPolicy policy(snapshot.weights());
  std::vector<float> mean_action;
  const actors::BatchPolicy act = [&](const float* obs, int n, float* action) {
    mean_action.resize(static_cast<size_t>(n) * policy.act_dim());
    policy.Act(obs, n, /*noise=*/nullptr, action, mean_action.data());
  };
  const auto& env_config = context_.config.env();
  const auto metrics = actors::Evaluate([&] { return actors::MakeEnv(env_config); }, act);

  msg::EvalResult result;
  result.set_env_step(snapshot.env_step());
  result.set_update(snapshot.update());
  result.set_final(snapshot.final());
  result.set_episodes(actors::MakeEnv(env_config)->EvaluationEpisodes());
  for (const auto& [name, value] : metrics) (*result.mutable_metrics())[name] = value;
  ++evaluations_;
  last_eval_seconds_ = std::chrono::duration<double>(Clock::now() - started).count();
  spdlog::debug("evaluator: step {} return {}", snapshot.env_step(),
                metrics.count("return") ? metrics.at("return") : 0.0);
  return result;
}

void EvaluatorService::AppendToCurve(const msg::EvalResult& result) {
  const bool fresh = curve_columns_.empty();
  if (fresh)
    for (const auto& [name, value] : result.metrics()) curve_columns_.push_back(name);
  if (fresh) std::sort(curve_columns_.begin(), curve_columns_.end());
  std::ofstream out(curve_path_, fresh ? std::ios::trunc : std::ios::app);
  if (fresh) {
    out << "step,update,final";
    for (const auto& name : curve_columns_) out << "," << name;
    out << "\n";
  }
  out.precision(10);
  out << result.env_step() << "," << result.update() << "," << (result.final() ? 1 : 0);
  for (const auto& name : curve_columns_) {
    const auto found = result.metrics().find(name);
    out << ",";
    if (found != result.metrics().end()) out << found->second;
  }
  out << "\n";
  if (!out) throw std::runtime_error(curve_path_.string() + ": cannot write the curve");
}

void EvaluatorService::PublishStats() {
  msg::Stats stats;
  stats.set_role("evaluator");
  (*stats.mutable_values())["evaluations"] = static_cast<double>(evaluations_);
  (*stats.mutable_values())["last_eval_s"] = last_eval_seconds_;
  stats_.Publish(stats);
}

}  // namespace unthrottle::deploy
