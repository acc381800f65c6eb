#include "replay/table.h"

#include <gtest/gtest.h>

#include <map>
#include <set>
#include <stdexcept>
#include <vector>

#include "common/seeding.h"
#include "tests/replay/test_data.h"

namespace unthrottle::replay {
namespace {

using test_data::kActDim;
using test_data::kObsDim;
using test_data::MakeBatch;
using test_data::RowValue;

TableOptions Options(uint64_t capacity, uint64_t seed = 11) {
  TableOptions options;
  options.capacity = capacity;
  options.obs_dim = kObsDim;
  options.act_dim = kActDim;
  options.sampler_seed = seed;
  return options;
}

// The step whose row sits in `slot`, read back from the reward column.
uint64_t StepAt(const Table& table, uint64_t slot) {
  const ColumnView reward = table.Columns()[2];
  EXPECT_EQ(reward.name, "reward");
  return static_cast<uint64_t>(reinterpret_cast<const float*>(reward.data)[slot]);
}

TEST(TableTest, InsertWritesEveryColumnOfEveryRow) {
  Table table(Options(/*capacity=*/8));
  const msg::TransitionBatch batch = MakeBatch(/*actor=*/2, /*first_step=*/1, /*count=*/3);
  table.Insert(batch);
  EXPECT_EQ(table.size(), 3u);
  EXPECT_EQ(table.cursor().next, 3u);
  EXPECT_EQ(table.cursor().rows_inserted, 3u);

  std::map<std::string, ColumnView> columns;
  for (const ColumnView& column : table.Columns()) columns.emplace(column.name, column);
  auto floats = [&](const char* name) {
    return reinterpret_cast<const float*>(columns.at(name).data);
  };
  for (int i = 0; i < 3 * static_cast<int>(kObsDim); ++i) {
    EXPECT_EQ(floats("obs")[i], batch.obs(i));
    EXPECT_EQ(floats("next_obs")[i], batch.next_obs(i));
  }
  for (int i = 0; i < 3 * static_cast<int>(kActDim); ++i) {
    EXPECT_EQ(floats("action")[i], batch.action(i));
    EXPECT_EQ(floats("blame")[i], batch.blame(i));
  }
  const auto* actor_id = reinterpret_cast<const uint32_t*>(columns.at("actor_id").data);
  const auto* episode_id = reinterpret_cast<const uint64_t*>(columns.at("episode_id").data);
  const auto* policy_version = reinterpret_cast<const uint64_t*>(columns.at("policy_version").data);
  const auto* step_in_episode =
      reinterpret_cast<const uint32_t*>(columns.at("step_in_episode").data);
  const auto* terminated = reinterpret_cast<const uint8_t*>(columns.at("terminated").data);
  const auto* truncated = reinterpret_cast<const uint8_t*>(columns.at("truncated").data);
  for (int row = 0; row < 3; ++row) {
    EXPECT_EQ(floats("reward")[row], batch.reward(row));
    EXPECT_EQ(actor_id[row], 2u);
    EXPECT_EQ(episode_id[row], batch.episode_id(row));
    EXPECT_EQ(policy_version[row], batch.policy_version(row));
    EXPECT_EQ(step_in_episode[row], batch.step_in_episode(row));
    EXPECT_EQ(terminated[row], batch.terminated(row) ? 1 : 0);
    EXPECT_EQ(truncated[row], batch.truncated(row) ? 1 : 0);
  }
}

TEST(TableTest, WrapsAroundOverwritingTheOldestRows) {
  Table table(Options(/*capacity=*/5));
  table.Insert(MakeBatch(/*actor=*/0, /*first_step=*/1, /*count=*/3));
  table.Insert(MakeBatch(/*actor=*/0, /*first_step=*/4, /*count=*/4));
  EXPECT_EQ(table.size(), 5u);
  EXPECT_EQ(table.cursor().next, 2u);
  EXPECT_EQ(table.cursor().rows_inserted, 7u);
  const std::vector<uint64_t> expected{6, 7, 3, 4, 5};
  for (uint64_t slot = 0; slot < 5; ++slot) EXPECT_EQ(StepAt(table, slot), expected[slot]);
}

TEST(TableTest, BatchLargerThanCapacityKeepsItsLastRows) {
  Table table(Options(/*capacity=*/4));
  table.Insert(MakeBatch(/*actor=*/0, /*first_step=*/1, /*count=*/1));
  table.Insert(MakeBatch(/*actor=*/0, /*first_step=*/2, /*count=*/6));
  // As if steps 2..7 went in one by one from slot 1: slots 1, 2, 3, 0, 1, 2.
  EXPECT_EQ(table.size(), 4u);
  EXPECT_EQ(table.cursor().next, 3u);
  EXPECT_EQ(table.cursor().rows_inserted, 7u);
  const std::vector<uint64_t> expected{5, 6, 7, 4};
  for (uint64_t slot = 0; slot < 4; ++slot) EXPECT_EQ(StepAt(table, slot), expected[slot]);
}

TEST(TableTest, SampledRowsAreWholeStoredRows) {
  Table table(Options(/*capacity=*/10));
  table.Insert(MakeBatch(/*actor=*/1, /*first_step=*/1, /*count=*/3));
  msg::SampleBatch batch;
  table.Sample(/*request_index=*/9, /*batch_size=*/500, &batch);
  EXPECT_EQ(batch.request_index(), 9u);
  EXPECT_EQ(batch.batch_size(), 500u);
  EXPECT_EQ(batch.obs_dim(), kObsDim);
  EXPECT_EQ(batch.act_dim(), kActDim);
  ASSERT_EQ(batch.obs_size(), 500 * static_cast<int>(kObsDim));
  ASSERT_EQ(batch.next_obs_size(), 500 * static_cast<int>(kObsDim));
  ASSERT_EQ(batch.action_size(), 500 * static_cast<int>(kActDim));
  ASSERT_EQ(batch.blame_size(), 500 * static_cast<int>(kActDim));
  ASSERT_EQ(batch.reward_size(), 500);
  ASSERT_EQ(batch.terminated_size(), 500);
  ASSERT_EQ(batch.truncated_size(), 500);
  std::set<uint64_t> seen;
  for (int row = 0; row < 500; ++row) {
    const float value = batch.reward(row);
    const uint64_t step = static_cast<uint64_t>(value) - 100000;
    ASSERT_GE(step, 1u);
    ASSERT_LE(step, 3u);
    seen.insert(step);
    EXPECT_EQ(value, RowValue(1, step));
    for (uint32_t i = 0; i < kObsDim; ++i) {
      EXPECT_EQ(batch.obs(row * kObsDim + i), value + 0.25f * i);
      EXPECT_EQ(batch.next_obs(row * kObsDim + i), -value - 0.25f * i);
    }
    for (uint32_t i = 0; i < kActDim; ++i) {
      EXPECT_EQ(batch.action(row * kActDim + i), value + 0.5f * i);
      EXPECT_EQ(batch.blame(row * kActDim + i), static_cast<float>((step + i) % 2));
    }
    EXPECT_EQ(batch.terminated(row), step % 5 == 0 ? 1.0f : 0.0f);
    EXPECT_EQ(batch.truncated(row), step % 7 == 0 ? 1.0f : 0.0f);
  }
  EXPECT_EQ(seen.size(), 3u);
}

TEST(TableTest, SamplesEveryStoredRowEquallyOften) {
  Table table(Options(/*capacity=*/4));
  table.Insert(MakeBatch(/*actor=*/0, /*first_step=*/1, /*count=*/6));
  msg::SampleBatch batch;
  table.Sample(/*request_index=*/1, /*batch_size=*/40000, &batch);
  std::map<uint64_t, int> counts;
  for (float reward : batch.reward()) ++counts[static_cast<uint64_t>(reward)];
  // Only the four surviving rows (steps 3..6), each close to 10000 times.
  ASSERT_EQ(counts.size(), 4u);
  for (const auto& [step, count] : counts) {
    EXPECT_GE(step, 3u);
    EXPECT_NEAR(count, 10000, 400) << "step " << step;
  }
}

TEST(TableTest, SameSeedAndInsertsGiveTheSameBatches) {
  auto batches = [](uint64_t seed) {
    Table table(Options(/*capacity=*/16, seed));
    std::vector<float> rewards;
    msg::SampleBatch batch;
    for (uint64_t step = 1; step <= 40; step += 4) {
      table.Insert(MakeBatch(/*actor=*/0, step, /*count=*/4));
      table.Sample(step, /*batch_size=*/8, &batch);
      rewards.insert(rewards.end(), batch.reward().begin(), batch.reward().end());
    }
    return rewards;
  };
  const uint64_t seed = DeriveSeed(/*run_seed=*/3, SeedRole::kReplaySampler);
  EXPECT_EQ(batches(seed), batches(seed));
  EXPECT_NE(batches(seed), batches(DeriveSeed(/*run_seed=*/4, SeedRole::kReplaySampler)));
}

TEST(TableTest, RestoredSamplerContinuesTheSameStream) {
  Table table(Options(/*capacity=*/8));
  table.Insert(MakeBatch(/*actor=*/0, /*first_step=*/1, /*count=*/8));
  msg::SampleBatch first;
  table.Sample(/*request_index=*/1, /*batch_size=*/16, &first);
  Table copy(Options(/*capacity=*/8, /*seed=*/999));
  copy.Insert(MakeBatch(/*actor=*/0, /*first_step=*/1, /*count=*/8));
  copy.Restore(table.cursor(), table.sampler_state());
  msg::SampleBatch expected;
  msg::SampleBatch actual;
  table.Sample(/*request_index=*/2, /*batch_size=*/16, &expected);
  copy.Sample(/*request_index=*/2, /*batch_size=*/16, &actual);
  EXPECT_EQ(expected.SerializeAsString(), actual.SerializeAsString());
}

TEST(TableTest, RefusesZeroCapacityOrDimensions) {
  TableOptions options = Options(/*capacity=*/0);
  EXPECT_THROW(Table{options}, std::invalid_argument);
  options = Options(/*capacity=*/4);
  options.obs_dim = 0;
  EXPECT_THROW(Table{options}, std::invalid_argument);
}

TEST(TableTest, RestoreRefusesAnImpossibleCursor) {
  Table table(Options(/*capacity=*/4));
  const Rng::State sampler = table.sampler_state();
  EXPECT_THROW(table.Restore(TableCursor{/*size=*/5, /*next=*/1, /*rows_inserted=*/5}, sampler),
               std::invalid_argument);
  EXPECT_THROW(table.Restore(TableCursor{/*size=*/2, /*next=*/3, /*rows_inserted=*/2}, sampler),
               std::invalid_argument);
  EXPECT_THROW(table.Restore(TableCursor{/*size=*/4, /*next=*/4, /*rows_inserted=*/9}, sampler),
               std::invalid_argument);
  EXPECT_NO_THROW(table.Restore(TableCursor{/*size=*/4, /*next=*/1, /*rows_inserted=*/9}, sampler));
}

}  // namespace
}  // namespace unthrottle::replay
