#pragma once
// The evaluator role: evaluates every evaluation snapshot deterministically on the run's
// fixed evaluation set, publishes the result on `eval_results` and appends it to the run's
// curve (<run_dir>/curve.csv, deploy/curve_file.h). Returns on stop, on Control STOP, or on
// Control CUT, not after the final snapshot: a snapshot it missed while it was restarted
// may still come again after the final one (the learner waits for its snapshots to be
// evaluated before it cuts).
//
// Results go to the launcher and the learner (which keeps a snapshot until its result
// arrives, as its acknowledgment): before publishing, the evaluator waits for both readers
// (DiscoveryWait: a line in the log every 5 s; past reader_timeout Run throws, naming the
// evaluator, the readers and `eval_results`), publishing its stats each second meanwhile and
// returning on stop, STOP or CUT.
// A snapshot already on the curve (the learner publishes one again when it saw no result) is
// not evaluated twice: its result is published again from the curve.
//
// Restoring (a resumed run, a restarted evaluator), it reads the curve first and appends to
// it; otherwise the first result starts a fresh curve.

#include <chrono>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "common/role_context.h"
#include "deploy/snapshot_evaluation.h"
#include "proto/wire/pubsub.h"
#include "unthrottle/messages.pb.h"

namespace unthrottle::deploy {

struct EvaluatorServiceOptions {
  // A volatile result published before both readers matched is lost to the late one; a minute
  // is far more than a role of one run takes to start (the actor's and the learner's waits).
  static constexpr std::chrono::seconds kReaderTimeout{60};

  bool restore = false;
  std::chrono::steady_clock::duration reader_timeout = kReaderTimeout;  // positive
};

class EvaluatorService {
 public:
  // Readers of eval_results a result waits for: the launcher and the learner.
  static constexpr int kResultReaders = 2;

  // Throws std::invalid_argument for an unknown environment or a reader_timeout that is not
  // positive, std::runtime_error for a curve that does not parse when restoring.
  explicit EvaluatorService(const RoleContext& context, EvaluatorServiceOptions options = {});
  // Throws std::runtime_error when the readers of a result do not match within reader_timeout.
  void Run();

 private:
  // EvaluateSnapshot (snapshot_evaluation.h), timed for the stats.
  msg::EvalResult Evaluate(const msg::EvalSnapshot& snapshot);
  // Whether Control STOP or CUT came (after it, the last stats went out).
  bool StopCommanded();
  // Until kResultReaders read eval_results: true; false on stop, STOP or CUT.
  bool AwaitResultReaders();
  void PublishStats();

  const RoleContext& context_;
  const std::chrono::steady_clock::duration reader_timeout_;
  wire::Subscriber<msg::EvalSnapshot> snapshots_;
  wire::Subscriber<msg::Control> control_;
  wire::Publisher<msg::EvalResult> results_;
  wire::Publisher<msg::Stats> stats_;
  std::filesystem::path curve_path_;
  std::optional<CurveWriter> curve_;  // made once the curve was read back (restoring)
  // Every result on the curve, by (env_step, final).
  std::map<std::pair<uint64_t, bool>, msg::EvalResult> evaluated_;
  uint64_t evaluations_ = 0;
  uint64_t repeats_ = 0;
  uint64_t rejected_ = 0;  // snapshots whose weights did not load
  double last_eval_seconds_ = 0;
};

}  // namespace unthrottle::deploy
