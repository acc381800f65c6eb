#pragma once
// One environment step as an actor collected it, before it is sent (docs/ARCHITECTURE.md "Data
// shapes"), and how it joins a TransitionBatch.

#include <cstdint>
#include <string>
#include <vector>

#include "unthrottle/messages.pb.h"

namespace unthrottle::actors {

struct Transition {
  Transition() = default;
  Transition(int obs_dim, int act_dim)
      : obs(obs_dim), action(act_dim), mean_action(act_dim), next_obs(obs_dim) {}

  std::vector<float> obs;          // obs_dim
  std::vector<float> action;       // act_dim, the action applied (sampled or uniform)
  std::vector<float> mean_action;  // act_dim, tanh(mu) of the acting policy
  float reward = 0;
  std::vector<float> next_obs;  // obs_dim
  bool terminated = false;
  bool truncated = false;
  uint32_t env_index = 0;
  uint64_t episode_id = 0;
  uint32_t step_in_episode = 0;  // 0 for an episode's first step
  uint64_t policy_version = 0;   // of the policy that computed mean_action
};

// Appends `transition` with `blame` (act_dim values, each 0 or 1; nullptr: none, for a
// transition whose blame is not known yet) to `batch` and counts it.
// The batch's header fields (actor_id, dims, actor_steps) are the sender's to set.
void AppendTransition(const Transition& transition, const float* blame,
                      msg::TransitionBatch& batch);

// Row `row` of `batch` (its blame left out), the inverse of AppendTransition. Throws
// std::invalid_argument naming the field when the batch's fields do not hold `row` with its
// obs_dim and act_dim.
Transition TransitionAt(const msg::TransitionBatch& batch, int row);

}  // namespace unthrottle::actors
