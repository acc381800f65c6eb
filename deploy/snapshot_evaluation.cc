#include "deploy/snapshot_evaluation.h"

#include <algorithm>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <utility>

#include "actors/env.h"
#include "actors/evaluation.h"
#include "actors/policy/eigen_policy.h"
#include "common/curve_csv.h"

namespace unthrottle::deploy {

msg::EvalResult EvaluateSnapshot(const config::EnvConfig& env, const msg::EvalSnapshot& snapshot) {
  const std::unique_ptr<actors::Env> probe = actors::MakeEnv(env);
  const actors::EnvSpec& spec = probe->spec();
  actors::RequireSpaces(snapshot.weights(), spec.obs_dim, spec.act_dim, spec.name);
  actors::EigenPolicy policy(snapshot.weights());
  std::vector<float> mean_action;
  const actors::BatchPolicy act = [&](const float* obs, int n, float* action) {
    mean_action.resize(static_cast<size_t>(n) * policy.act_dim());
    policy.Act(obs, n, /*noise=*/nullptr, action, mean_action.data());
  };
  const auto metrics = actors::Evaluate([&] { return actors::MakeEnv(env); }, act);

  msg::EvalResult result;
  result.set_env_step(snapshot.env_step());
  result.set_update(snapshot.update());
  result.set_final(snapshot.final());
  result.set_episodes(probe->EvaluationEpisodes());
  for (const auto& [name, value] : metrics) (*result.mutable_metrics())[name] = value;
  return result;
}

CurveWriter::CurveWriter(std::filesystem::path path, std::vector<std::string> columns)
    : path_(std::move(path)), columns_(std::move(columns)) {}

void CurveWriter::Append(const msg::EvalResult& result) {
  const bool fresh = columns_.empty();
  if (fresh) {
    for (const auto& [name, value] : result.metrics()) columns_.push_back(name);
    std::sort(columns_.begin(), columns_.end());
  }
  std::ofstream out(path_, fresh ? std::ios::trunc : std::ios::app);
  if (fresh) out << CurveHeader(columns_);
  out << CurveRow(result, columns_);
  out.flush();
  if (!out) throw std::runtime_error(path_.string() + ": cannot write the curve");
}

}  // namespace unthrottle::deploy
