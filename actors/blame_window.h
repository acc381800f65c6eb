#pragma once
// The blame window of one environment (docs/ALGORITHM.md section 3): the most recent `history`
// transitions of the current episode wait unsent, so that a failure can blame them.
//
// - A transition pushed out of the window by a newer one leaves with blame 0.
// - When the episode ends, the window empties, oldest first. If the episode failed (crash or
//   out of road; success and time-out are not failures), transition t gets, per action
//   dimension d, blame_d = 1[a_on <= |mean_action_d| <= 1 - delta] with the mean action
//   recorded when t was collected; otherwise blame 0.
// - Environments without failure semantics (EnvSpec.has_failures false) hold nothing back:
//   every transition leaves at once with blame 1 on every dimension.
//
// Storage for `history` transitions is allocated once; Add and Flush only copy.

#include <string>
#include <vector>

#include "actors/transition.h"
#include "unthrottle/messages.pb.h"

namespace unthrottle::actors {

struct BlameRule {
  int history = 100;     // transitions held back (actor.blame_history)
  double a_on = 0.9;     // lower edge of the band on |mean action| (actor.blame_a_on)
  double delta = 0.001;  // the band ends at 1 - delta (actor.blame_delta)
  bool has_failures = false;
};

class BlameWindow {
 public:
  // Throws std::invalid_argument on a negative history or non-positive dimensions.
  BlameWindow(int obs_dim, int act_dim, const BlameRule& rule);

  // Takes the next transition of the current episode; throws std::invalid_argument when its
  // dimensions are not the window's. Appends to `out`
  // whatever leaves the window because of it: the oldest held transition once more than
  // `history` are held (blame 0), or, without failure semantics, `transition` itself
  // (blame 1).
  void Add(const Transition& transition, msg::TransitionBatch& out);

  // Empties the window into `out`, oldest first, with the blame of an episode that ended
  // with `failure`. FAILURE_NONE also serves an episode cut short by the actor stopping: it
  // did not fail.
  void Flush(msg::FailureKind failure, msg::TransitionBatch& out);

  // Transitions currently held back.
  int held() const { return count_; }

  // Resuming a run: the held transitions, oldest first (the window's whole state: whether
  // the episode failed is known only when it ends, and the window then empties).
  std::vector<Transition> Held() const;
  // Replaces what the window holds by `held` (what Held returned), oldest first. Throws
  // std::invalid_argument, with the window unchanged, when `held` is more than the window
  // holds or a transition does not have its dimensions (HeldProblem).
  void Hold(const std::vector<Transition>& held);
  // Why Hold would refuse `held`, or an empty string.
  std::string HeldProblem(const std::vector<Transition>& held) const;

 private:
  // Whether `transition` has the window's dimensions.
  bool Fits(const Transition& transition) const;

  int obs_dim_;
  int act_dim_;
  BlameRule rule_;
  std::vector<Transition> ring_;  // `history` slots; the oldest held is at begin_
  int begin_ = 0;
  int count_ = 0;
  std::vector<float> blame_;  // act_dim scratch
};

}  // namespace unthrottle::actors
