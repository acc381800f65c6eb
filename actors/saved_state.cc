#include "actors/saved_state.h"

#include <utility>

#include "actors/actor_state_file.h"

namespace unthrottle::actors {

std::optional<std::string> SavedStateMisfit(const state::ActorState& saved,
                                            const std::string& run_id, uint32_t actor_id,
                                            const EnvSpec& spec, int num_envs) {
  std::string misfit;
  if (saved.run_id() != run_id) misfit = "run " + saved.run_id();
  if (saved.actor_id() != actor_id) misfit = "actor " + std::to_string(saved.actor_id());
  if (saved.env_name() != spec.name || saved.obs_dim() != static_cast<uint32_t>(spec.obs_dim) ||
      saved.act_dim() != static_cast<uint32_t>(spec.act_dim) || saved.envs_size() != num_envs)
    misfit = "environment " + saved.env_name() + " x " + std::to_string(saved.envs_size());
  if (misfit.empty()) return std::nullopt;
  return misfit;
}

std::optional<Resumption> PlanResume(const state::ActorState& saved, uint64_t have) {
  Resumption resumption;
  resumption.log.Reset(saved.unacknowledged().empty()
                           ? saved.sent()
                           : saved.unacknowledged(0).sent_after() -
                                 saved.unacknowledged(0).batch().count());
  for (const state::SentBatch& sent : saved.unacknowledged())
    resumption.log.Add(sent.batch(), sent.sent_after());
  if (resumption.log.sent() != saved.sent()) return std::nullopt;
  std::optional<std::vector<msg::TransitionBatch>> missing = resumption.log.After(have);
  if (!missing) return std::nullopt;
  resumption.missing = std::move(*missing);
  return resumption;
}

state::ActorState MakeSavedState(const std::string& run_id, uint32_t actor_id, const EnvSpec& spec,
                                 const ActorCore& core, const Collector::State& collector,
                                 uint64_t episodes,
                                 const std::optional<msg::PolicyWeights>& policy) {
  state::ActorState saved;
  saved.set_format_version(kActorStateFormat);
  saved.set_run_id(run_id);
  saved.set_actor_id(actor_id);
  saved.set_env_name(spec.name);
  saved.set_obs_dim(static_cast<uint32_t>(spec.obs_dim));
  saved.set_act_dim(static_cast<uint32_t>(spec.act_dim));
  saved.set_cut_update(core.cut().value_or(0));
  saved.set_sent(core.sent());
  saved.set_episodes(episodes);
  CollectorStateToProto(collector, &saved);
  if (policy) *saved.mutable_policy() = *policy;
  for (auto& [sent_after, batch] : core.log().Unacknowledged()) {
    state::SentBatch* kept = saved.add_unacknowledged();
    kept->set_sent_after(sent_after);
    *kept->mutable_batch() = std::move(batch);
  }
  return saved;
}

}  // namespace unthrottle::actors
