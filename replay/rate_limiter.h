#pragma once
// The replay ratio as pure bookkeeping (docs/ARCHITECTURE.md "Flow control" and "The run
// protocol"): when the learner's sample request k may be served, and how many environment steps
// each actor may have taken. No clocks, no threads, no wire: the replay service asks and records.
//
// Units: steps and inserts are environment transitions; requests are sample requests (one per
// gradient update), indexed k = 1, 2, ... Notation: ls = learning_starts, ups =
// updates_per_step, L = max_step_lead, T = total_steps, N = num_actors, I = inserted_total
// (rows stored), E = collected_total (environment steps the actors reported taking), S =
// requests served.
//
// Collected, not inserted, paces the run. An actor holds the newest transitions of a running
// episode in its blame windows (docs/ALGORITHM.md section 3) and reports its steps
// (TransitionBatch.actor_steps) with every batch, also with one that carries none of them, so
// E_i >= I_i, and E_i - I_i is what actor i holds back. A request is servable once enough
// steps were *collected*; the sample is drawn from the rows stored, which leaves the held-back
// transitions of running episodes out, as a single-process implementation of the window does.
// Credit counts collected steps too. Where nothing is held back (environments without
// failures), E == I and this is the protocol as counted in rows.
//
//   request k is servable  iff  E >= ls + ceil(k / ups)
//   global allowance       G  = min(T, ls + ceil((S + 1) / ups) + L - 1)
//   actor credit           C_i (absolute: actor i may have taken C_i steps in total), with
//                          sum_i C_i <= G <= T, C_i >= E_i, C_i never decreasing, and
//                          C_0 == G for N = 1.
//
// ceil(k / ups) is computed as the least n with floor(n * ups) >= k in double arithmetic, the
// same arithmetic as the learner's U = floor((T - ls) * ups) and the actors' required policy
// version, so that request U is servable at I = T however ups rounds (ups = 0.7: k = 21 needs
// 30 steps, not the 31 of a naive ceil(21 / 0.7) == ceil(30.000000000000004)).
//
// State: O(N). Every method is O(1) except the constructor, RecordServe and Restore, which
// hand out credit in O(N log N).
//
// The sum of credit can pass G (even T) only when an actor reported more steps than it was
// granted (RecordInsert, RecordCollected), which an actor that follows the protocol never
// does; then no credit is granted until G is above the sum again.
//
// Not thread-safe: the replay service's loop thread owns it.

#include <cstdint>
#include <vector>

namespace unthrottle::replay {

struct RateLimiterOptions {
  uint64_t learning_starts = 0;
  double updates_per_step = 1.0;
  uint64_t max_step_lead = 1;
  uint64_t total_steps = 0;
  uint32_t num_actors = 1;
};

class RateLimiter {
 public:
  // Everything that changes; with the options, all a snapshot must keep.
  struct State {
    uint64_t inserted_total = 0;
    uint64_t served = 0;
    std::vector<uint64_t> actor_inserted;  // N entries, summing to inserted_total
    std::vector<uint64_t> actor_credit;    // N entries, C_i >= actor_collected[i]
    uint64_t learner_waits = 0;
    uint64_t actor_waits = 0;
    // N entries, E_i >= actor_inserted[i]; empty (a state from before collected steps were
    // counted) means equal to actor_inserted.
    std::vector<uint64_t> actor_collected;
  };

  // Grants the initial allowance G = min(T, ls + ceil(1 / ups) + L - 1) at once. Throws
  // std::invalid_argument naming the option when ups is not positive and finite, or L, T or N
  // is zero.
  explicit RateLimiter(const RateLimiterOptions& options);

  // The inserted_total at which request k (1-based) becomes servable: ls + ceil(k / ups).
  // StepsToServe(0) == ls. Monotone in k.
  uint64_t StepsToServe(uint64_t k) const;

  // Whether request k may be served now: collected_total >= StepsToServe(k). Never blocks;
  // once true it stays true (collected steps only grow).
  bool CanServe(uint64_t k) const { return collected_total_ >= StepsToServe(k); }

  // Records that request k arrived; counts one learner wait when it cannot be served yet.
  void RecordRequest(uint64_t k);

  // Records that actor `actor_id` (< N) contributed `steps` transitions to the table; its
  // collected steps are at least its stored ones (RecordCollected).
  void RecordInsert(uint32_t actor_id, uint64_t steps);

  // Records that actor `actor_id` (< N) reported having taken `actor_steps` steps in total
  // (TransitionBatch.actor_steps); a report below an earlier one changes nothing. Raises that
  // actor's credit to what it has used if it ran past it (an actor that ignored its credit),
  // and counts one actor wait when the actor has now used all its credit while the budget is
  // not exhausted (it must wait for the learner).
  void RecordCollected(uint32_t actor_id, uint64_t actor_steps);

  // Records that one request was served (the caller checked CanServe). S grows by one, which
  // may raise G; the new room G - sum_i C_i goes to the (not withdrawn) actors with the least
  // unused credit
  // (C_i - actor_inserted_i), levelling them; a remainder that cannot be levelled goes one
  // step each to the actors granted least so far, then the lowest ids.
  void RecordServe();

  // Actor `actor_id` (< N) is taken for gone (the replay has not heard from it for a while,
  // replay_service.h): its unused credit C_i - E_i goes back, C_i = E_i, and is handed to
  // the other actors at once; it gets no credit while withdrawn. Without this, a lost actor's
  // unused credit would hold back the last steps of the budget for good. Returns the steps
  // taken back (0 when already withdrawn). Not kept by snapshots: a restored replay hears from
  // every actor anew.
  uint64_t Withdraw(uint32_t actor_id);
  // A withdrawn actor was heard from again: it takes part in Grant again (from the next room
  // on). Steps it reports beyond its credit count as for any actor that ran past its credit
  // (RecordCollected); past total_steps its batches are refused (ReplayCore::Admit).
  void Rejoin(uint32_t actor_id);
  bool withdrawn(uint32_t actor_id) const { return withdrawn_[actor_id]; }

  // G, in steps: min(T, StepsToServe(S + 1) + L - 1).
  uint64_t Allowance() const;
  // C_i, in steps taken by that actor since the start of the run.
  uint64_t actor_credit(uint32_t actor_id) const { return state_.actor_credit[actor_id]; }
  uint64_t actor_inserted(uint32_t actor_id) const { return state_.actor_inserted[actor_id]; }
  uint64_t inserted_total() const { return state_.inserted_total; }
  // E_i and E: environment steps reported collected, by actor i and by all.
  uint64_t actor_collected(uint32_t actor_id) const { return state_.actor_collected[actor_id]; }
  uint64_t collected_total() const { return collected_total_; }
  uint64_t served() const { return state_.served; }
  // sum_i C_i: steps granted to all actors together.
  uint64_t granted_total() const { return granted_total_; }
  // True once sum_i C_i == T: no actor will get more credit.
  bool budget_exhausted() const { return granted_total_ >= options_.total_steps; }

  // Updates served per step collected past learning_starts: S / (E - ls); 0 while E <= ls.
  // Converges to ups in a run that keeps the learner busy.
  double MeasuredRatio() const;
  // How far collection is ahead of what the served updates needed, in steps:
  // E - ls - S / ups. At most about L once learning started; negative before.
  double Lead() const;
  uint64_t learner_waits() const { return state_.learner_waits; }
  uint64_t actor_waits() const { return state_.actor_waits; }

  const RateLimiterOptions& options() const { return options_; }
  const State& state() const { return state_; }
  // Replaces the state (snapshot restore). Throws std::invalid_argument when it does not fit
  // the options: wrong number of actors, actor_inserted not summing to inserted_total,
  // collected steps below the stored ones, or a credit below what its actor used. Then grants what
  // the options allow beyond it (a restored run with a larger T continues).
  void Restore(const State& state);

 private:
  // Hands out G - sum_i C_i as RecordServe describes.
  void Grant();

  RateLimiterOptions options_;
  State state_;
  uint64_t granted_total_ = 0;
  uint64_t collected_total_ = 0;  // sum_i actor_collected
  std::vector<bool> withdrawn_;   // N entries
};

}  // namespace unthrottle::replay
