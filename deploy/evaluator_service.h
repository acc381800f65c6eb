#pragma once
// The evaluator role: evaluates every evaluation snapshot deterministically on the run's
// fixed evaluation set, publishes the result on `eval_results` and appends it to the run's
// curve (<run_dir>/curve.csv). Returns after the final snapshot, on stop, or on Control STOP.

#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "common/role_context.h"
#include "proto/wire/pubsub.h"
#include "unthrottle/messages.pb.h"

namespace unthrottle::deploy {

class EvaluatorService {
 public:
  explicit EvaluatorService(const RoleContext& context);
  void Run();

 private:
  msg::EvalResult Evaluate(const msg::EvalSnapshot& snapshot);
  void AppendToCurve(const msg::EvalResult& result);
  void PublishStats();

  const RoleContext& context_;
  wire::Subscriber<msg::EvalSnapshot> snapshots_;
  wire::Subscriber<msg::Control> control_;
  wire::Publisher<msg::EvalResult> results_;
  wire::Publisher<msg::Stats> stats_;
  std::filesystem::path curve_path_;
  std::vector<std::string> curve_columns_;  // metric names, fixed by the first result
  uint64_t evaluations_ = 0;
  double last_eval_seconds_ = 0;
};

}  // namespace unthrottle::deploy
