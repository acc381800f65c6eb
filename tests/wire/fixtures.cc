#include "tests/wire/fixtures.h"

#include <unistd.h>

#include <atomic>

namespace unthrottle::wire::testing {

std::string UniqueRunId(const std::string& tag) {
  static std::atomic<int> counter{0};
  return "test-" + tag + "-" + std::to_string(getpid()) + "-" + std::to_string(counter++);
}

ParticipantOptions Options(const std::string& run_id, const std::string& sender,
                           const std::string& profile) {
  ParticipantOptions options;
  options.run_id = run_id;
  options.sender = sender;
  options.profile = profile;
  if (profile == "multihost" || profile == "secure") options.peers = {"127.0.0.1"};
  return options;
}

msg::TransitionBatch ToyBatch(uint64_t index, uint32_t count) {
  msg::TransitionBatch batch;
  batch.set_actor_id(static_cast<uint32_t>(index % 7));
  batch.set_obs_dim(2);
  batch.set_act_dim(1);
  batch.set_count(count);
  for (uint32_t i = 0; i < count; ++i) {
    const float base = static_cast<float>(index) + 0.25f * static_cast<float>(i);
    batch.add_obs(base);
    batch.add_obs(-base);
    batch.add_action(0.5f);
    batch.add_mean_action(0.25f);
    batch.add_reward(base * 0.001f);
    batch.add_next_obs(base + 1);
    batch.add_next_obs(-base - 1);
    batch.add_terminated(i % 2 == 0);
    batch.add_truncated(false);
    batch.add_blame(1.0f);
    batch.add_env_index(i);
    batch.add_episode_id(index);
    batch.add_step_in_episode(i);
    batch.add_policy_version(index / 3);
  }
  batch.set_actor_steps(index * count);
  return batch;
}

msg::SampleBatch LargeSampleBatch(uint64_t index, size_t bytes) {
  constexpr uint32_t kObs = 259, kAct = 2;
  // Per row: obs and next_obs, action and blame, reward, terminated, truncated (floats).
  const size_t row_bytes = 4 * (2 * kObs + 2 * kAct + 3);
  const uint32_t rows = static_cast<uint32_t>(bytes / row_bytes);
  msg::SampleBatch batch;
  batch.set_request_index(index);
  batch.set_batch_size(rows);
  batch.set_obs_dim(kObs);
  batch.set_act_dim(kAct);
  batch.set_env_steps(index * 10);
  for (uint32_t r = 0; r < rows; ++r) {
    for (uint32_t j = 0; j < kObs; ++j) {
      batch.add_obs(static_cast<float>(index + r) + 0.001f * static_cast<float>(j));
      batch.add_next_obs(static_cast<float>(index + r) - 0.001f * static_cast<float>(j));
    }
    for (uint32_t j = 0; j < kAct; ++j) {
      batch.add_action(0.1f * static_cast<float>(j));
      batch.add_blame(static_cast<float>((r + j) % 2));
    }
    batch.add_reward(static_cast<float>(r));
    batch.add_terminated(0);
    batch.add_truncated(r % 5 == 0 ? 1 : 0);
  }
  return batch;
}

msg::PolicyWeights Weights(uint64_t version, size_t bytes) {
  msg::PolicyWeights weights;
  weights.set_version(version);
  weights.set_obs_dim(259);
  weights.set_act_dim(2);
  msg::Tensor* tensor = weights.add_tensors();
  tensor->set_name("hidden.0.weight");
  const int64_t count = static_cast<int64_t>(bytes / 4);
  tensor->add_shape(count);
  for (int64_t i = 0; i < count; ++i)
    tensor->add_data(static_cast<float>(version) + 1e-4f * static_cast<float>(i % 1000));
  return weights;
}

uint64_t Fnv1a(std::string_view bytes, uint64_t hash) {
  for (char c : bytes) {
    hash ^= static_cast<uint8_t>(c);
    hash *= 1099511628211ull;
  }
  return hash;
}

}  // namespace unthrottle::wire::testing
