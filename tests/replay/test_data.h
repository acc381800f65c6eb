#pragma once
// Transition batches and run configs for the replay tests. Every value of a row encodes the
// actor and the actor's step it came from, so a test can tell which row ended up where.

#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>

#include "replay/table.h"
#include "unthrottle/config.pb.h"
#include "unthrottle/messages.pb.h"

namespace unthrottle::replay::test_data {

inline constexpr uint32_t kObsDim = 3;
inline constexpr uint32_t kActDim = 2;

// The value a row of `actor` at its 1-based `step` carries in every float field (offset by
// the element index so elements differ too).
inline float RowValue(uint32_t actor, uint64_t step) {
  return static_cast<float>(actor * 100000 + step);
}

// Steps first_step .. first_step + count - 1 of one actor; actor_steps is the last one.
inline msg::TransitionBatch MakeBatch(uint32_t actor, uint64_t first_step, uint32_t count,
                                      uint32_t obs_dim = kObsDim, uint32_t act_dim = kActDim) {
  msg::TransitionBatch batch;
  batch.set_actor_id(actor);
  batch.set_obs_dim(obs_dim);
  batch.set_act_dim(act_dim);
  batch.set_count(count);
  for (uint32_t row = 0; row < count; ++row) {
    const uint64_t step = first_step + row;
    const float value = RowValue(actor, step);
    for (uint32_t i = 0; i < obs_dim; ++i) batch.add_obs(value + 0.25f * i);
    for (uint32_t i = 0; i < act_dim; ++i) batch.add_action(value + 0.5f * i);
    for (uint32_t i = 0; i < act_dim; ++i) batch.add_mean_action(value);
    batch.add_reward(value);
    for (uint32_t i = 0; i < obs_dim; ++i) batch.add_next_obs(-value - 0.25f * i);
    batch.add_terminated(step % 5 == 0);
    batch.add_truncated(step % 7 == 0);
    for (uint32_t i = 0; i < act_dim; ++i) batch.add_blame(static_cast<float>((step + i) % 2));
    batch.add_env_index(0);
    batch.add_episode_id(step / 10);
    batch.add_step_in_episode(static_cast<uint32_t>(step % 10));
    batch.add_policy_version(step / 2);
  }
  batch.set_actor_steps(first_step + count - 1);
  return batch;
}

inline config::RunConfig MakeConfig(int64_t capacity, int64_t learning_starts = 0,
                                    double updates_per_step = 1.0, int64_t max_step_lead = 1,
                                    int64_t total_steps = 1000, int num_actors = 1) {
  config::RunConfig config;
  config.set_run_id("replay-test");
  config.set_seed(7);
  config.set_total_steps(total_steps);
  config.mutable_env()->set_obs_dim(kObsDim);
  config.mutable_env()->set_act_dim(kActDim);
  config.mutable_replay()->set_capacity(capacity);
  config.mutable_replay()->set_learning_starts(learning_starts);
  config.mutable_replay()->set_updates_per_step(updates_per_step);
  config.mutable_replay()->set_max_step_lead(max_step_lead);
  config.mutable_actor()->set_num_actors(num_actors);
  return config;
}

// Slots [0, size) of every column byte for byte, the cursor and the sampler state.
inline void ExpectSameTable(const Table& expected, const Table& actual) {
  ASSERT_EQ(expected.cursor().size, actual.cursor().size);
  EXPECT_EQ(expected.cursor().next, actual.cursor().next);
  EXPECT_EQ(expected.cursor().rows_inserted, actual.cursor().rows_inserted);
  const auto expected_columns = expected.Columns();
  const auto actual_columns = actual.Columns();
  ASSERT_EQ(expected_columns.size(), actual_columns.size());
  for (size_t c = 0; c < expected_columns.size(); ++c) {
    ASSERT_EQ(expected_columns[c].name, actual_columns[c].name);
    ASSERT_EQ(expected_columns[c].row_bytes, actual_columns[c].row_bytes);
    EXPECT_EQ(0, std::memcmp(expected_columns[c].data, actual_columns[c].data,
                             expected_columns[c].row_bytes * expected.size()))
        << "column " << expected_columns[c].name << " differs";
  }
  const Rng::State a = expected.sampler_state();
  const Rng::State b = actual.sampler_state();
  for (int i = 0; i < 4; ++i) EXPECT_EQ(a.words[i], b.words[i]);
  EXPECT_EQ(a.has_spare, b.has_spare);
}

}  // namespace unthrottle::replay::test_data
