#pragma once
// The run protocol's arithmetic, written once for every role that follows it: the learner
// (how many updates, when to evaluate), the actors (which policy version they need), the
// launcher (which evaluations a complete curve has). The replay's rate limiter states the
// same rule from the other side (replay/rate_limiter.h) and uses the same double arithmetic.
//
// With T = total_steps, ls = replay.learning_starts, ups = replay.updates_per_step,
// L = actor.max_weight_lag, E = eval.eval_every:
// - U = floor((T - ls) * ups) updates in the run, 0 when T <= ls.
// - After n environment steps collected, min(U, max(0, floor((n - ls) * ups))) updates are due
//   (0 when n <= ls).
// - An actor that estimates n steps collected acts only with a policy of version >=
//   min(U, due(n) - L) (negative: any policy).
// - Evaluations (each an EvalSnapshot of the learner): at step 0 when eval.eval_at_start, at
//   each multiple of E below T, and the final one, which stands for T.
//
// Cost: O(1) per call, except the evaluation lists, O(steps returned). Plain values, copyable.

#include <cstdint>
#include <vector>

#include "unthrottle/config.pb.h"

namespace unthrottle {

class RunProtocol {
 public:
  // Reads the fields above from a validated configuration (common/run_config.h).
  explicit RunProtocol(const config::RunConfig& config);

  // U.
  uint64_t total_updates() const { return total_updates_; }
  int64_t learning_starts() const { return learning_starts_; }
  double updates_per_step() const { return updates_per_step_; }
  int64_t max_weight_lag() const { return max_weight_lag_; }
  bool eval_at_start() const { return eval_at_start_; }

  // Updates due after `steps` collected: min(U, max(0, floor((steps - ls) * ups))).
  int64_t UpdatesDue(int64_t steps) const;
  // The least policy version an actor may act with after `steps` collected (estimated):
  // min(U, UpdatesDue(steps) - L); negative when any version will do.
  int64_t RequiredVersion(int64_t steps) const;

  // The scheduled evaluation steps s other than the final one, in increasing order: 0 when
  // eval_at_start, and each multiple of E below T.
  std::vector<uint64_t> EvaluationSteps() const;
  // The multiples s of E with `after` < s <= `through` and s < T, in increasing order: the
  // evaluations a learner owes once the batches it trained on report `through` steps, having
  // owed those up to `after` before.
  std::vector<uint64_t> EvaluationsDue(uint64_t after, uint64_t through) const;

 private:
  int64_t total_steps_;
  int64_t learning_starts_;
  double updates_per_step_;
  int64_t max_weight_lag_;
  uint64_t eval_every_;
  bool eval_at_start_;
  uint64_t total_updates_;
};

}  // namespace unthrottle
