#include "replay/batch_validation.h"

#include <cmath>
#include <sstream>

namespace unthrottle::replay {
namespace {

std::string Describe(float value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

// The first problem of a length check: `field` has `actual` values where `count * width`
// are needed.
template <class Field>
std::optional<std::string> CheckLength(const char* field, const Field& values, uint64_t count,
                                       uint64_t width, const char* width_name) {
  const uint64_t expected = count * width;
  if (static_cast<uint64_t>(values.size()) == expected) return std::nullopt;
  std::string need = "count " + std::to_string(count);
  if (width_name) need += " * " + std::string(width_name) + " " + std::to_string(width);
  return std::string(field) + " has " + std::to_string(values.size()) + " values, expected " +
         need + " = " + std::to_string(expected);
}

std::optional<std::string> CheckFinite(const char* field,
                                       const google::protobuf::RepeatedField<float>& values,
                                       uint64_t width) {
  for (int i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) {
      return std::string(field) + " row " + std::to_string(i / width) + " (element " +
             std::to_string(i % width) + ") is " + Describe(values[i]);
    }
  }
  return std::nullopt;
}

}  // namespace

std::optional<std::string> ValidateBatch(const msg::TransitionBatch& batch, const BatchSpec& spec) {
  if (batch.obs_dim() != spec.obs_dim) {
    return "obs_dim is " + std::to_string(batch.obs_dim()) + ", the run's observation space has " +
           std::to_string(spec.obs_dim);
  }
  if (batch.act_dim() != spec.act_dim) {
    return "act_dim is " + std::to_string(batch.act_dim()) + ", the run's action space has " +
           std::to_string(spec.act_dim);
  }
  if (batch.actor_id() >= spec.num_actors) {
    return "actor_id " + std::to_string(batch.actor_id()) + " is not below num_actors " +
           std::to_string(spec.num_actors);
  }
  const uint64_t count = batch.count();
  const uint64_t obs = spec.obs_dim;
  const uint64_t act = spec.act_dim;
  for (auto problem : {CheckLength("obs", batch.obs(), count, obs, "obs_dim"),
                       CheckLength("action", batch.action(), count, act, "act_dim"),
                       CheckLength("mean_action", batch.mean_action(), count, act, "act_dim"),
                       CheckLength("reward", batch.reward(), count, 1, nullptr),
                       CheckLength("next_obs", batch.next_obs(), count, obs, "obs_dim"),
                       CheckLength("terminated", batch.terminated(), count, 1, nullptr),
                       CheckLength("truncated", batch.truncated(), count, 1, nullptr),
                       CheckLength("blame", batch.blame(), count, act, "act_dim"),
                       CheckLength("env_index", batch.env_index(), count, 1, nullptr),
                       CheckLength("episode_id", batch.episode_id(), count, 1, nullptr),
                       CheckLength("step_in_episode", batch.step_in_episode(), count, 1, nullptr),
                       CheckLength("policy_version", batch.policy_version(), count, 1, nullptr)}) {
    if (problem) return problem;
  }
  if (batch.actor_steps() < count) {
    return "actor_steps " + std::to_string(batch.actor_steps()) + " is below count " +
           std::to_string(count) +
           " (the steps the actor had taken when it sent the batch include the batch's own)";
  }
  for (auto problem :
       {CheckFinite("obs", batch.obs(), obs), CheckFinite("action", batch.action(), act),
        CheckFinite("mean_action", batch.mean_action(), act),
        CheckFinite("reward", batch.reward(), 1), CheckFinite("next_obs", batch.next_obs(), obs)}) {
    if (problem) return problem;
  }
  for (int i = 0; i < batch.blame_size(); ++i) {
    const float blame = batch.blame(i);
    if (blame != 0.0f && blame != 1.0f) {
      return "blame row " + std::to_string(i / act) + " (element " + std::to_string(i % act) +
             ") is " + Describe(blame) + ", must be 0 or 1";
    }
  }
  for (int i = 0; i < batch.env_index_size(); ++i) {
    if (batch.env_index(i) >= spec.envs_per_actor) {
      return "env_index row " + std::to_string(i) + " is " + std::to_string(batch.env_index(i)) +
             ", not below envs_per_actor " + std::to_string(spec.envs_per_actor);
    }
  }
  return std::nullopt;
}

}  // namespace unthrottle::replay
