#pragma once
// What the evaluator role does with one evaluation snapshot, without the wire: evaluate its
// weights on the environment's fixed evaluation set (actors/evaluation.h) and append the
// result to the run's curve. The evaluator service (evaluator_service.h) and serial mode
// (serial_host.h) both call these, so a curve row means the same in every mode.
//
// Cost: EvaluateSnapshot runs the whole evaluation set (Env::EvaluationEpisodes episodes);
// CurveWriter::Append opens, appends one line and flushes.

#include <filesystem>
#include <string>
#include <vector>

#include "unthrottle/config.pb.h"
#include "unthrottle/messages.pb.h"

namespace unthrottle::deploy {

// The result of `snapshot` on env's evaluation set: env_step, update and final copied from
// the snapshot, the episodes evaluated and the metrics of actors::Evaluate. Deterministic:
// the same weights and environment config give the same result bit for bit. Throws
// std::invalid_argument when the weights do not fit the environment or fail the policy's
// checks, or the environment is unknown.
msg::EvalResult EvaluateSnapshot(const config::EnvConfig& env, const msg::EvalSnapshot& snapshot);

// Appends results to a curve file (deploy/curve_file.h, common/curve_csv.h).
class CurveWriter {
 public:
  // `columns`: the metric names of a curve read back (it is appended to); empty: the first
  // Append starts the file afresh with the first result's metrics, sorted, as columns.
  explicit CurveWriter(std::filesystem::path path, std::vector<std::string> columns = {});

  // Throws std::runtime_error naming the file when it cannot be written.
  void Append(const msg::EvalResult& result);

  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
  std::vector<std::string> columns_;
};

}  // namespace unthrottle::deploy
