#pragma once
// The learner's side of the evaluator: publishes the evaluation snapshots LearnerCore holds on
// `eval_snapshots`, takes their acknowledgments (EvalResult) from `eval_results`, publishes
// again those LearnerCore says are due (LearnerCore::kEvalResend, while a reader is matched),
// and runs the two waits for acknowledgments: at the cut and after the final snapshot
// (LearnerCore::AwaitsCutAcknowledgments / AwaitsFinalAcknowledgments). What to send, when to
// send it again and how long to wait is LearnerCore's (tested without DDS); this unit holds
// the two endpoints and what it saw of the evaluator: whether its reader ever matched (the
// first send waits for it, later ones do not) and whether its writer was ever seen (only
// then does the learner wait for the final result). Learner protocol: learner_service.h.
//
// Cost: Send and Republish publish each snapshot handed out once; TakeResults O(results
// taken) after waiting at most its timeout. Not thread-safe.

#include <chrono>
#include <functional>

#include "learner/learner_core.h"
#include "proto/wire/participant.h"
#include "proto/wire/pubsub.h"
#include "unthrottle/messages.pb.h"

namespace unthrottle::learner {

class EvalChannel {
 public:
  using Clock = std::chrono::steady_clock;

  // The endpoints on `participant`. Throws WireError when one fails.
  explicit EvalChannel(wire::Participant& participant);

  // Readers matched on eval_snapshots now.
  int MatchedReaders() const { return snapshots_.MatchedReaders(); }
  // Whether an evaluator's writer on eval_results was ever matched (at a TakeResults).
  bool evaluator_seen() const { return evaluator_seen_; }

  // Publishes `core`'s queued snapshots. The first time there are any, it calls
  // `wait_for_reader` first (it waits until MatchedReaders() >= 1); false when that returns
  // false (stopped or suspended while waiting: they stay queued, and go into the checkpoint).
  // True, publishing nothing, when none are queued.
  bool Send(LearnerCore& core, const std::function<bool()>& wait_for_reader);
  // Hands the results that arrived to `core` as acknowledgments, waiting at most `timeout`
  // for the first.
  void TakeResults(LearnerCore& core, std::chrono::milliseconds timeout);
  // Publishes again the sent snapshots `core` says are due, when a reader is matched.
  void Republish(LearnerCore& core);

  // The waits, in rounds: take results (at most `poll` each), publish again what is due,
  // then call `each_round` (the learner's stats; after the final snapshot also its control,
  // where STOP or the host's signal ends the wait). AwaitCut starts the cut (BeginCut) and
  // waits while core.AwaitsCutAcknowledgments with an evaluator matched now; AwaitFinal
  // while core.AwaitsFinalAcknowledgments(evaluator_seen()).
  void AwaitCut(LearnerCore& core, std::chrono::milliseconds poll,
                const std::function<void()>& each_round);
  void AwaitFinal(LearnerCore& core, std::chrono::milliseconds poll,
                  const std::function<void()>& each_round);

 private:
  void Round(LearnerCore& core, std::chrono::milliseconds poll,
             const std::function<void()>& each_round);

  wire::Publisher<msg::EvalSnapshot> snapshots_;
  wire::Subscriber<msg::EvalResult> results_;
  bool reader_matched_ = false;
  bool evaluator_seen_ = false;
};

}  // namespace unthrottle::learner
