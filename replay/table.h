#pragma once
// The replay table: a ring of transitions stored column by column, and the uniform sampler
// over it.
//
// Each field of a transition is one contiguous column (obs: capacity x obs_dim floats, ...),
// so inserting a batch is one memcpy per column (two where the ring wraps) and a sampled row is
// one memcpy per column. When the ring is full the oldest rows are overwritten.
//
// Stored per row: what the learner needs (obs, action, reward, next_obs, terminated,
// truncated, blame[act_dim]) and where the row came from (actor_id, env_index, episode_id,
// step_in_episode, policy_version). mean_action is not stored: no update reads it, and it
// would add act_dim floats per row.
//
// State and cost (R = obs_dim, A = act_dim, n = rows of a batch, B = batch size):
//   memory  capacity * (8 R + 8 A + 38) bytes, allocated once at construction
//   Insert  O(n (R + A)) copies, no allocation
//   Sample  O(B (R + A)) copies
//
// Not thread-safe: the replay service's loop thread owns it.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "common/seeding.h"
#include "unthrottle/messages.pb.h"

namespace unthrottle::replay {

struct TableOptions {
  uint64_t capacity = 1000000;  // rows
  uint32_t obs_dim = 0;
  uint32_t act_dim = 0;
  // Seed of the sampler's stream (DeriveSeed(run seed, SeedRole::kReplaySampler)).
  uint64_t sampler_seed = 0;
};

// One column as raw bytes: rows are `row_bytes` apart, slot i starts at data + i * row_bytes.
struct ColumnView {
  std::string name;
  const char* data;
  size_t row_bytes;
};
struct MutableColumnView {
  std::string name;
  char* data;
  size_t row_bytes;
};

// Where the ring stands.
struct TableCursor {
  uint64_t size = 0;           // rows stored, <= capacity; slots [0, size) hold them
  uint64_t next = 0;           // slot the next row goes to
  uint64_t rows_inserted = 0;  // rows ever inserted (overwritten ones included)
};

class Table {
 public:
  // Throws std::invalid_argument when capacity, obs_dim or act_dim is zero.
  explicit Table(const TableOptions& options);

  // Appends the batch's rows in order, overwriting the oldest rows once full (a batch larger
  // than the capacity leaves only its last `capacity` rows). The batch must have passed
  // ValidateBatch (batch_validation.h) for this table's dimensions; Insert does not re-check.
  void Insert(const msg::TransitionBatch& batch);

  // Fills `out` with `batch_size` rows drawn uniformly with replacement from the stored rows
  // (terminated/truncated as 0.0/1.0) and sets request_index, batch_size, obs_dim, act_dim;
  // env_steps is the caller's. Advances the sampler by one draw per row (more on the rare
  // rejection of Lemire's method), so equal seeds and equal inserts give equal batches.
  // Requires size() > 0.
  void Sample(uint64_t request_index, uint32_t batch_size, msg::SampleBatch* out);
  // The same with another generator; the table's own sampler is neither used nor advanced.
  void Sample(uint64_t request_index, uint32_t batch_size, Rng& sampler, msg::SampleBatch* out);

  uint64_t capacity() const { return options_.capacity; }
  uint32_t obs_dim() const { return options_.obs_dim; }
  uint32_t act_dim() const { return options_.act_dim; }
  uint64_t size() const { return cursor_.size; }
  const TableCursor& cursor() const { return cursor_; }
  Rng::State sampler_state() const { return sampler_.state(); }

  // Every column, in a fixed order; the snapshot writes slots [0, size) of each.
  std::vector<ColumnView> Columns() const;
  std::vector<MutableColumnView> MutableColumns();

  // Sets the cursor and the sampler after the columns were filled through MutableColumns
  // (snapshot restore). Throws std::invalid_argument for a cursor this table cannot have
  // (size > capacity, next >= capacity, a partly filled ring whose next != size).
  void Restore(const TableCursor& cursor, const Rng::State& sampler);

 private:
  TableOptions options_;
  TableCursor cursor_;
  Rng sampler_;
  std::vector<float> obs_;
  std::vector<float> action_;
  std::vector<float> reward_;
  std::vector<float> next_obs_;
  std::vector<uint8_t> terminated_;
  std::vector<uint8_t> truncated_;
  std::vector<float> blame_;
  std::vector<uint32_t> actor_id_;
  std::vector<uint32_t> env_index_;
  std::vector<uint64_t> episode_id_;
  std::vector<uint32_t> step_in_episode_;
  std::vector<uint64_t> policy_version_;
};

}  // namespace unthrottle::replay
