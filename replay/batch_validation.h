#pragma once
// The gate in front of the table: a transition batch is stored whole only if every part of it
// is what the run's spaces and actors allow, so one bad message never corrupts stored data.

#include <cstdint>
#include <optional>
#include <string>

#include "unthrottle/messages.pb.h"

namespace unthrottle::replay {

// What a batch must match: the run's spaces and actors (config env.*, actor.*).
struct BatchSpec {
  uint32_t obs_dim = 0;
  uint32_t act_dim = 0;
  uint32_t num_actors = 0;
  uint32_t envs_per_actor = 0;
};

// Checks, in this order, stopping at the first problem:
//   obs_dim and act_dim equal the spec's; actor_id < num_actors;
//   every array's length agrees with count (obs/next_obs count*obs_dim, action/mean_action/
//   blame count*act_dim, the others count); actor_steps >= count (the steps the actor
//   had taken when it sent the batch include the batch's own);
//   obs, action, mean_action, reward, next_obs finite; blame 0 or 1; env_index <
//   envs_per_actor.
// Returns nullopt for a good batch, else the reason, naming the field and, for a bad value,
// the row within the batch (0-based): "obs row 3 (element 1) is nan".
// O(count * (obs_dim + act_dim)).
std::optional<std::string> ValidateBatch(const msg::TransitionBatch& batch, const BatchSpec& spec);

}  // namespace unthrottle::replay
