#include "replay/table.h"

#include <algorithm>
#include <cstring>
#include <stdexcept>

namespace unthrottle::replay {
namespace {

static_assert(sizeof(bool) == sizeof(uint8_t), "terminated/truncated are copied as bytes");

// Copies `rows` rows of `width` elements from `source` into a ring column, starting at slot
// `first` and wrapping to slot 0 after the last slot.
template <class Column, class Source>
void CopyIntoRing(const Source* source, size_t width, uint64_t rows, uint64_t first,
                  uint64_t capacity, std::vector<Column>& column) {
  static_assert(sizeof(Column) == sizeof(Source), "columns are copied bytewise");
  const uint64_t head = std::min(rows, capacity - first);
  std::memcpy(column.data() + first * width, source, head * width * sizeof(Column));
  if (rows > head) {
    std::memcpy(column.data(), source + head * width, (rows - head) * width * sizeof(Column));
  }
}

template <class Column>
void FillRing(Column value, uint64_t rows, uint64_t first, uint64_t capacity,
              std::vector<Column>& column) {
  const uint64_t head = std::min(rows, capacity - first);
  std::fill_n(column.begin() + first, head, value);
  std::fill_n(column.begin(), rows - head, value);
}

template <class Column>
ColumnView View(const char* name, const std::vector<Column>& column, size_t width) {
  return {name, reinterpret_cast<const char*>(column.data()), width * sizeof(Column)};
}

template <class Column>
MutableColumnView MutableView(const char* name, std::vector<Column>& column, size_t width) {
  return {name, reinterpret_cast<char*>(column.data()), width * sizeof(Column)};
}

}  // namespace

Table::Table(const TableOptions& options) : options_(options), sampler_(options.sampler_seed) {
  if (options.capacity == 0) throw std::invalid_argument("replay table: capacity must be positive");
  if (options.obs_dim == 0 || options.act_dim == 0) {
    throw std::invalid_argument("replay table: obs_dim and act_dim must be positive (got " +
                                std::to_string(options.obs_dim) + ", " +
                                std::to_string(options.act_dim) + ")");
  }
  const uint64_t rows = options.capacity;
  obs_.resize(rows * options.obs_dim);
  action_.resize(rows * options.act_dim);
  reward_.resize(rows);
  next_obs_.resize(rows * options.obs_dim);
  terminated_.resize(rows);
  truncated_.resize(rows);
  blame_.resize(rows * options.act_dim);
  actor_id_.resize(rows);
  env_index_.resize(rows);
  episode_id_.resize(rows);
  step_in_episode_.resize(rows);
  policy_version_.resize(rows);
}

void Table::Insert(const msg::TransitionBatch& batch) {
  const uint64_t capacity = options_.capacity;
  const uint64_t count = batch.count();
  if (count == 0) return;
  // Of a batch larger than the ring only the last `capacity` rows survive; skip the rest.
  const uint64_t rows = std::min(count, capacity);
  const uint64_t skipped = count - rows;
  const uint64_t first = (cursor_.next + skipped) % capacity;
  const size_t obs = options_.obs_dim;
  const size_t act = options_.act_dim;

  CopyIntoRing(batch.obs().data() + skipped * obs, obs, rows, first, capacity, obs_);
  CopyIntoRing(batch.action().data() + skipped * act, act, rows, first, capacity, action_);
  CopyIntoRing(batch.reward().data() + skipped, 1, rows, first, capacity, reward_);
  CopyIntoRing(batch.next_obs().data() + skipped * obs, obs, rows, first, capacity, next_obs_);
  CopyIntoRing(batch.terminated().data() + skipped, 1, rows, first, capacity, terminated_);
  CopyIntoRing(batch.truncated().data() + skipped, 1, rows, first, capacity, truncated_);
  CopyIntoRing(batch.blame().data() + skipped * act, act, rows, first, capacity, blame_);
  FillRing<uint32_t>(batch.actor_id(), rows, first, capacity, actor_id_);
  CopyIntoRing(batch.env_index().data() + skipped, 1, rows, first, capacity, env_index_);
  CopyIntoRing(batch.episode_id().data() + skipped, 1, rows, first, capacity, episode_id_);
  CopyIntoRing(batch.step_in_episode().data() + skipped, 1, rows, first, capacity,
               step_in_episode_);
  CopyIntoRing(batch.policy_version().data() + skipped, 1, rows, first, capacity, policy_version_);

  cursor_.next = (cursor_.next + count) % capacity;
  cursor_.size = std::min(capacity, cursor_.size + count);
  cursor_.rows_inserted += count;
}

void Table::Sample(uint64_t request_index, uint32_t batch_size, msg::SampleBatch* out) {
  Sample(request_index, batch_size, sampler_, out);
}

void Table::Sample(uint64_t request_index, uint32_t batch_size, Rng& sampler,
                   msg::SampleBatch* out) {
  if (cursor_.size == 0) throw std::logic_error("replay table: Sample on an empty table");
  const size_t obs = options_.obs_dim;
  const size_t act = options_.act_dim;
  out->Clear();
  out->set_request_index(request_index);
  out->set_batch_size(batch_size);
  out->set_obs_dim(options_.obs_dim);
  out->set_act_dim(options_.act_dim);
  auto sized = [](google::protobuf::RepeatedField<float>* field, size_t n) {
    field->Resize(static_cast<int>(n), 0.0f);
    return field->mutable_data();
  };
  float* out_obs = sized(out->mutable_obs(), batch_size * obs);
  float* out_action = sized(out->mutable_action(), batch_size * act);
  float* out_reward = sized(out->mutable_reward(), batch_size);
  float* out_next_obs = sized(out->mutable_next_obs(), batch_size * obs);
  float* out_terminated = sized(out->mutable_terminated(), batch_size);
  float* out_truncated = sized(out->mutable_truncated(), batch_size);
  float* out_blame = sized(out->mutable_blame(), batch_size * act);
  for (size_t row = 0; row < batch_size; ++row) {
    const uint64_t slot = sampler.UniformIndex(cursor_.size);
    std::memcpy(out_obs + row * obs, obs_.data() + slot * obs, obs * sizeof(float));
    std::memcpy(out_action + row * act, action_.data() + slot * act, act * sizeof(float));
    out_reward[row] = reward_[slot];
    std::memcpy(out_next_obs + row * obs, next_obs_.data() + slot * obs, obs * sizeof(float));
    out_terminated[row] = terminated_[slot] ? 1.0f : 0.0f;
    out_truncated[row] = truncated_[slot] ? 1.0f : 0.0f;
    std::memcpy(out_blame + row * act, blame_.data() + slot * act, act * sizeof(float));
  }
}

std::vector<ColumnView> Table::Columns() const {
  const size_t obs = options_.obs_dim;
  const size_t act = options_.act_dim;
  return {View("obs", obs_, obs),
          View("action", action_, act),
          View("reward", reward_, 1),
          View("next_obs", next_obs_, obs),
          View("terminated", terminated_, 1),
          View("truncated", truncated_, 1),
          View("blame", blame_, act),
          View("actor_id", actor_id_, 1),
          View("env_index", env_index_, 1),
          View("episode_id", episode_id_, 1),
          View("step_in_episode", step_in_episode_, 1),
          View("policy_version", policy_version_, 1)};
}

std::vector<MutableColumnView> Table::MutableColumns() {
  const size_t obs = options_.obs_dim;
  const size_t act = options_.act_dim;
  return {MutableView("obs", obs_, obs),
          MutableView("action", action_, act),
          MutableView("reward", reward_, 1),
          MutableView("next_obs", next_obs_, obs),
          MutableView("terminated", terminated_, 1),
          MutableView("truncated", truncated_, 1),
          MutableView("blame", blame_, act),
          MutableView("actor_id", actor_id_, 1),
          MutableView("env_index", env_index_, 1),
          MutableView("episode_id", episode_id_, 1),
          MutableView("step_in_episode", step_in_episode_, 1),
          MutableView("policy_version", policy_version_, 1)};
}

void Table::Restore(const TableCursor& cursor, const Rng::State& sampler) {
  const uint64_t capacity = options_.capacity;
  const bool consistent = cursor.size <= capacity && cursor.next < capacity &&
                          (cursor.size == capacity || cursor.next == cursor.size) &&
                          cursor.rows_inserted >= cursor.size;
  if (!consistent) {
    throw std::invalid_argument("replay table: cursor (size " + std::to_string(cursor.size) +
                                ", next " + std::to_string(cursor.next) + ", rows_inserted " +
                                std::to_string(cursor.rows_inserted) +
                                ") is impossible for capacity " + std::to_string(capacity));
  }
  cursor_ = cursor;
  sampler_ = Rng(sampler);
}

}  // namespace unthrottle::replay
