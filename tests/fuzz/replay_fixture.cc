#include "tests/fuzz/replay_fixture.h"

#include <cmath>
#include <cstring>

#include "tests/fuzz/fuzz_target.h"

namespace unthrottle::fuzz {

config::RunConfig SmallReplayRun() {
  config::RunConfig config;
  config.set_run_id("fuzz");
  config.set_seed(11);
  config.set_total_steps(kTotalSteps);
  config.mutable_env()->set_obs_dim(kObsDim);
  config.mutable_env()->set_act_dim(kActDim);
  config.mutable_replay()->set_capacity(kCapacity);
  config.mutable_replay()->set_learning_starts(2);
  config.mutable_replay()->set_updates_per_step(1.0);
  config.mutable_replay()->set_max_step_lead(4);
  config.mutable_actor()->set_num_actors(kNumActors);
  config.mutable_actor()->set_envs_per_actor(kEnvsPerActor);
  return config;
}

msg::TransitionBatch WellFormedBatch(uint32_t actor, uint64_t first_step, uint32_t count) {
  msg::TransitionBatch batch;
  batch.set_actor_id(actor);
  batch.set_obs_dim(kObsDim);
  batch.set_act_dim(kActDim);
  batch.set_count(count);
  for (uint32_t row = 0; row < count; ++row) {
    const uint64_t step = first_step + row;
    const float value = static_cast<float>(actor * 1000 + step);
    for (uint32_t i = 0; i < kObsDim; ++i) {
      batch.add_obs(value + 0.25f * static_cast<float>(i));
      batch.add_next_obs(-value - 0.25f * static_cast<float>(i));
    }
    batch.add_action(0.5f);
    batch.add_mean_action(0.25f);
    batch.add_reward(-0.01f * value);
    batch.add_terminated(step % 5 == 0);
    batch.add_truncated(step % 7 == 0);
    batch.add_blame(static_cast<float>(step % 2));
    batch.add_env_index(static_cast<uint32_t>(step % kEnvsPerActor));
    batch.add_episode_id(step / 10);
    batch.add_step_in_episode(static_cast<uint32_t>(step % 10));
    batch.add_policy_version(step / 2);
  }
  batch.set_actor_steps(first_step + count - 1);
  return batch;
}

TableImage ImageOf(const replay::Table& table) {
  TableImage image;
  for (const replay::ColumnView& column : table.Columns())
    image.columns.emplace_back(column.data, column.row_bytes * table.capacity());
  image.cursor = table.cursor();
  return image;
}

void CheckStoredRowsAreValid(const replay::Table& table) {
  for (const replay::ColumnView& column : table.Columns()) {
    const size_t bytes = column.row_bytes * table.size();
    if (column.name == "obs" || column.name == "action" || column.name == "reward" ||
        column.name == "next_obs" || column.name == "blame") {
      for (size_t at = 0; at < bytes; at += sizeof(float)) {
        float value;
        std::memcpy(&value, column.data + at, sizeof(float));
        FUZZ_CHECK(std::isfinite(value), "stored " + column.name + " is not finite");
        if (column.name == "blame")
          FUZZ_CHECK(value == 0.0f || value == 1.0f, "stored blame is not 0 or 1");
      }
    } else if (column.name == "terminated" || column.name == "truncated") {
      for (size_t at = 0; at < bytes; ++at)
        FUZZ_CHECK(column.data[at] == 0 || column.data[at] == 1,
                   "stored " + column.name + " is not 0 or 1");
    } else if (column.name == "actor_id" || column.name == "env_index") {
      const uint32_t limit = column.name == "actor_id" ? kNumActors : kEnvsPerActor;
      for (size_t at = 0; at < bytes; at += sizeof(uint32_t)) {
        uint32_t value;
        std::memcpy(&value, column.data + at, sizeof(uint32_t));
        FUZZ_CHECK(value < limit, "stored " + column.name + " " + std::to_string(value));
      }
    }
  }
}

}  // namespace unthrottle::fuzz
