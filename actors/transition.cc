#include "actors/transition.h"

namespace unthrottle::actors {
namespace {

void Append(const std::vector<float>& values, google::protobuf::RepeatedField<float>* field) {
  field->Add(values.begin(), values.end());
}

}  // namespace

void AppendTransition(const Transition& transition, const float* blame,
                      msg::TransitionBatch& batch) {
  Append(transition.obs, batch.mutable_obs());
  Append(transition.action, batch.mutable_action());
  Append(transition.mean_action, batch.mutable_mean_action());
  batch.add_reward(transition.reward);
  Append(transition.next_obs, batch.mutable_next_obs());
  batch.add_terminated(transition.terminated);
  batch.add_truncated(transition.truncated);
  batch.mutable_blame()->Add(blame, blame + transition.action.size());
  batch.add_env_index(transition.env_index);
  batch.add_episode_id(transition.episode_id);
  batch.add_step_in_episode(transition.step_in_episode);
  batch.add_policy_version(transition.policy_version);
  batch.set_count(batch.count() + 1);
}

}  // namespace unthrottle::actors
