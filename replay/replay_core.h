#pragma once
// Everything the replay decides, without the wire: which transition batches enter the table,
// which sample requests are served and with what, and what credit each actor holds. The
// replay service feeds it what arrives and publishes what it returns; snapshots save and
// restore it.
//
// Per-actor sequence: TransitionBatch.actor_steps is the number of steps the actor had taken
// when it sent the batch, and an actor never sends more transitions than it took (it may hold
// some back for a while: blame windows; a batch may then carry none, only the report of its
// steps, which paces the run: rate_limiter.h). So a batch that would leave more transitions of its
// actor stored than actor_steps, inserted_i + count > actor_steps, repeats transitions already
// stored: an actor restarted from a credit older than its last batch, or a batch sent twice.
// It is rejected whole as a duplicate; the count of stored transitions per actor
// (RateLimiter::actor_inserted) is the per-writer sequence that snapshots keep. A batch is
// stored whole or not at all. A batch that says where it continues the actor's stream
// (sent_before) must continue exactly what is stored: before it is a duplicate, after it a
// hole (refused, counted as gap_batches: the actor sends the missing ones again).
//
// Faults and resume (deploy/run_folder.h): a request marked `repeat` for an index already
// served (a learner restarted from an older checkpoint) is served again at once from a
// second sampler stream (DeriveSeed(seed, kReplaySampler, 1)), so the run's own stream, and
// with it a lockstep run, is untouched; it counts as repeated_requests, not as progress (a
// repeat of an index still pending is simply accepted, of one not yet received queued). A
// request beyond served + 1 while nothing below it is pending (a learner resumed from a
// checkpoint newer than the snapshot this replay restored) means the learner did the indices
// between with another replay: they count as served (skipped_requests), which grants the
// credit they stand for.
//
// Cost: Admit O(count * (obs_dim + act_dim)); AddRequest O(log P) with P pending requests;
// ServeNext O(batch_size * (obs_dim + act_dim) + N log N). Not thread-safe.

#include <chrono>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "replay/batch_validation.h"
#include "replay/rate_limiter.h"
#include "replay/table.h"
#include "unthrottle/config.pb.h"
#include "unthrottle/messages.pb.h"

namespace unthrottle::replay {

// Requests for more rows than this are refused (a corrupt or hostile batch_size would
// otherwise allocate without bound).
inline constexpr uint32_t kMaxSampleBatchSize = 1 << 20;

struct ReplayCounters {
  uint64_t accepted_batches = 0;
  uint64_t rejected_batches = 0;   // failed ValidateBatch or would pass total_steps
  uint64_t duplicate_batches = 0;  // repeated transitions already stored
  uint64_t rejected_requests = 0;  // request_index 0, or batch_size 0 or too large
  uint64_t stale_requests = 0;     // an index already served or already pending
  // Not kept by snapshots: they count what happened since this replay started.
  uint64_t gap_batches = 0;        // refused: they would leave a hole in an actor's stream
  uint64_t repeated_requests = 0;  // served once more for a restarted learner
  uint64_t skipped_requests = 0;   // counted as served by an earlier replay
  // Refused: steps of an actor declared lost beyond the credit it was cut back to.
  uint64_t beyond_credit_batches = 0;
};

enum class Admission { kInserted, kRejected, kDuplicate };

struct AdmitResult {
  Admission admission;
  std::string reason;  // empty when inserted
};

class ReplayCore {
 public:
  using Clock = std::chrono::steady_clock;

  // What changes besides the table; with it, all a snapshot must keep.
  struct State {
    RateLimiter::State limiter;
    ReplayCounters counters;
    std::map<uint64_t, uint32_t> pending_requests;  // request_index -> batch_size
    uint64_t last_served_index = 0;
  };

  // The table, sampler seed, batch spec and rate limiter of the run: replay.*, env.obs_dim/
  // act_dim, actor.num_actors/envs_per_actor, total_steps, seed. Throws std::invalid_argument
  // naming the field when env.obs_dim or env.act_dim is unset or the options are unusable.
  explicit ReplayCore(const config::RunConfig& config);

  // Validates the batch and the actor's step sequence, then inserts it whole and records the
  // steps it reports (RateLimiter::RecordCollected), or returns why not (the reason names the
  // field and row, or the steps): also when its actor_steps would take the steps collected
  // past total_steps. Never modifies stored rows of a batch it refuses.
  AdmitResult Admit(const msg::TransitionBatch& batch);

  // Queues a request for ServeNext; counts one learner wait when it cannot be served at once.
  // Returns the reason when refused (and counts it).
  std::optional<std::string> AddRequest(const msg::SampleRequest& request);

  // Serves the lowest pending request if the rate limiter allows it now and the table holds
  // a row: fills `out` (rows from the sampler, env_steps = collected_total) and returns true;
  // otherwise false and `out` untouched. Serving may raise actors' credit.
  bool ServeNext(msg::SampleBatch* out);

  // True when nothing but a transition batch can let ServeNext serve, whatever requests
  // arrive meanwhile, repeats aside: the table is empty, or the next index to serve
  // (served + 1; every later one needs more steps) needs more steps than were collected. The
  // service then need not wake for requests: taking them with the next batch serves the same
  // rows. O(1).
  bool WaitsForSteps() const;

  // The credit message for one actor (< num_actors) as things stand.
  msg::Credit CreditFor(uint32_t actor_id) const;

  // Lost actors (replay_service.h says when the service calls these). An actor heard from
  // once (a batch, its stats) and then silent for `after`, or never heard from by the time
  // StartWatch set, is declared lost: its unused credit
  // goes to the other actors (RateLimiter::Withdraw), so the run completes without it. Heard
  // from again, it takes part in the credit again (RateLimiter::Rejoin), but whatever it
  // reports beyond the credit it was cut back to is refused (Admit): those steps may now be
  // another actor's, and counting both would take the run past total_steps. Such an actor
  // learns from its credit (max_actor_steps below the steps it took) that it must start over
  // from what the replay holds (actors/actor_core.h). Not kept by snapshots: a restored
  // replay hears from every actor anew.
  struct LostActor {
    uint32_t actor_id = 0;
    uint64_t credit_returned = 0;  // unused steps of credit handed to the others
    bool never_heard = false;      // not heard from within the start grace
  };
  // From `now` on, an actor not heard from within `start_grace` is declared lost then (one
  // that never appears would otherwise hold its share of the credit for good).
  void StartWatch(Clock::time_point now, Clock::duration start_grace);
  // Records that actor `actor_id` (< num_actors) was heard from at `now`; true when it had
  // been declared lost (it takes part again from now on).
  bool HeardFrom(uint32_t actor_id, Clock::time_point now);
  // Declares lost, and returns, every actor not lost yet that was heard from and has been
  // silent for `after` at `now`, or was never heard from and its start grace is over. O(N)
  // per call, O(N log N) per actor declared lost.
  std::vector<LostActor> DeclareLost(Clock::time_point now, Clock::duration after);
  bool lost(uint32_t actor_id) const { return liveness_[actor_id].lost; }
  // Actors declared lost since this replay started (one actor lost twice counts twice).
  uint64_t actors_lost() const { return actors_lost_; }

  const Table& table() const { return table_; }
  Table& mutable_table() { return table_; }
  const RateLimiter& limiter() const { return limiter_; }
  const ReplayCounters& counters() const { return counters_; }
  size_t pending_requests() const { return pending_.size(); }
  uint32_t num_actors() const { return limiter_.options().num_actors; }

  State state() const;
  // Replaces everything but the table (snapshot restore). Throws std::invalid_argument when
  // the limiter state does not fit this run (RateLimiter::Restore).
  void Restore(const State& state);

 private:
  BatchSpec spec_;
  Table table_;
  Rng repeat_sampler_;
  std::map<uint64_t, uint32_t> repeats_;  // indices served before, asked again
  RateLimiter limiter_;
  ReplayCounters counters_;
  std::map<uint64_t, uint32_t> pending_;
  uint64_t last_served_index_ = 0;
  struct Liveness {
    std::optional<Clock::time_point> heard;        // nullopt: never heard from
    std::optional<Clock::time_point> expected_by;  // StartWatch: heard from by then, or lost
    bool lost = false;
    bool credit_cut_back = false;  // declared lost at least once since this replay started
  };
  std::vector<Liveness> liveness_;  // per actor
  uint64_t actors_lost_ = 0;
};

}  // namespace unthrottle::replay
