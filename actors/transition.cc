#include "actors/transition.h"

#include <stdexcept>

namespace unthrottle::actors {
namespace {

void Append(const std::vector<float>& values, google::protobuf::RepeatedField<float>* field) {
  field->Add(values.begin(), values.end());
}

// `field`'s values [row * width, (row + 1) * width).
template <typename Field>
auto Row(const Field& field, int row, int width, const char* name) {
  const int64_t end = (static_cast<int64_t>(row) + 1) * width;
  if (row < 0 || width <= 0 || field.size() < end) {
    throw std::invalid_argument("TransitionBatch." + std::string(name) + ": " +
                                std::to_string(field.size()) + " values do not hold row " +
                                std::to_string(row) + " of width " + std::to_string(width));
  }
  return std::vector<typename Field::value_type>(field.begin() + (end - width),
                                                 field.begin() + end);
}

}  // namespace

Transition TransitionAt(const msg::TransitionBatch& batch, int row) {
  const int obs_dim = static_cast<int>(batch.obs_dim()),
            act_dim = static_cast<int>(batch.act_dim());
  Transition transition;
  transition.obs = Row(batch.obs(), row, obs_dim, "obs");
  transition.action = Row(batch.action(), row, act_dim, "action");
  transition.mean_action = Row(batch.mean_action(), row, act_dim, "mean_action");
  transition.reward = Row(batch.reward(), row, 1, "reward")[0];
  transition.next_obs = Row(batch.next_obs(), row, obs_dim, "next_obs");
  transition.terminated = Row(batch.terminated(), row, 1, "terminated")[0];
  transition.truncated = Row(batch.truncated(), row, 1, "truncated")[0];
  transition.env_index = Row(batch.env_index(), row, 1, "env_index")[0];
  transition.episode_id = Row(batch.episode_id(), row, 1, "episode_id")[0];
  transition.step_in_episode = Row(batch.step_in_episode(), row, 1, "step_in_episode")[0];
  transition.policy_version = Row(batch.policy_version(), row, 1, "policy_version")[0];
  return transition;
}

void AppendTransition(const Transition& transition, const float* blame,
                      msg::TransitionBatch& batch) {
  Append(transition.obs, batch.mutable_obs());
  Append(transition.action, batch.mutable_action());
  Append(transition.mean_action, batch.mutable_mean_action());
  batch.add_reward(transition.reward);
  Append(transition.next_obs, batch.mutable_next_obs());
  batch.add_terminated(transition.terminated);
  batch.add_truncated(transition.truncated);
  if (blame) batch.mutable_blame()->Add(blame, blame + transition.action.size());
  batch.add_env_index(transition.env_index);
  batch.add_episode_id(transition.episode_id);
  batch.add_step_in_episode(transition.step_in_episode);
  batch.add_policy_version(transition.policy_version);
  batch.set_count(batch.count() + 1);
}

}  // namespace unthrottle::actors
