#include "actors/actor_state_file.h"

#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

#include "actors/transition.h"
#include "common/durable_file.h"

namespace unthrottle::actors {
namespace {

void RngToProto(const Rng::State& rng, state::RngState* out) {
  for (uint64_t word : rng.words) out->add_words(word);
  out->set_has_spare(rng.has_spare);
  out->set_spare(rng.spare);
}

Rng::State RngFromProto(const state::RngState& saved, const std::string& what) {
  if (saved.words_size() != 4)
    throw std::invalid_argument(what + ": a generator state has 4 words, this one " +
                                std::to_string(saved.words_size()));
  Rng::State rng;
  for (int i = 0; i < 4; ++i) rng.words[i] = saved.words(i);
  rng.has_spare = saved.has_spare();
  rng.spare = saved.spare();
  return rng;
}

}  // namespace

std::filesystem::path ActorStatePath(const std::filesystem::path& run_dir, uint32_t actor_id) {
  return run_dir / "actor_state" / ("actor-" + std::to_string(actor_id) + ".state");
}

void WriteActorState(const state::ActorState& state, const std::filesystem::path& path) {
  std::string data;
  if (!state.SerializeToString(&data))
    throw std::runtime_error(path.string() + ": actor state does not serialise");
  WriteFileDurably(path, data);
}

std::optional<state::ActorState> ReadActorState(const std::filesystem::path& path) {
  std::error_code error;
  if (!std::filesystem::exists(path, error)) return std::nullopt;
  std::ifstream in(path, std::ios::binary);
  std::ostringstream data;
  data << in.rdbuf();
  if (!in.is_open() || in.bad())
    throw std::runtime_error(path.string() + ": cannot read actor state");
  state::ActorState saved;
  if (!saved.ParseFromString(data.str()))
    throw std::runtime_error(path.string() + ": not an actor state (does not parse)");
  if (saved.format_version() != kActorStateFormat)
    throw std::runtime_error(path.string() + ": actor state format " +
                             std::to_string(saved.format_version()) + ", this build reads " +
                             std::to_string(kActorStateFormat));
  return saved;
}

void CollectorStateToProto(const Collector::State& collector, state::ActorState* out) {
  out->set_steps(collector.steps);
  RngToProto(collector.policy_rng, out->mutable_policy_rng());
  out->set_next_episode_id(collector.next_episode_id);
  out->set_next_env(static_cast<uint32_t>(collector.next_env));
  for (const Collector::EnvState& env : collector.envs) {
    state::EnvSlot* slot = out->add_envs();
    RngToProto(env.episode_seeds, slot->mutable_episode_seeds());
    slot->set_episode_id(env.episode_id);
    slot->set_step_in_episode(env.step_in_episode);
    slot->set_train_return(env.train_return);
    slot->set_score(env.score);
    slot->mutable_obs()->Add(env.obs.begin(), env.obs.end());
    slot->set_has_env_state(env.env.has_value());
    if (env.env) slot->set_env_state(*env.env);
    if (env.episode) {
      slot->mutable_episode()->set_seed(env.episode->seed);
      slot->mutable_episode()->mutable_actions()->Add(env.episode->actions.begin(),
                                                      env.episode->actions.end());
    }
    if (!env.held.empty()) {
      msg::TransitionBatch* held = slot->mutable_held();
      held->set_obs_dim(static_cast<uint32_t>(env.held.front().obs.size()));
      held->set_act_dim(static_cast<uint32_t>(env.held.front().action.size()));
      for (const Transition& transition : env.held) AppendTransition(transition, nullptr, *held);
    }
  }
}

Collector::State CollectorStateFromProto(const state::ActorState& saved) {
  Collector::State collector;
  collector.steps = saved.steps();
  collector.policy_rng = RngFromProto(saved.policy_rng(), "policy_rng");
  collector.next_episode_id = saved.next_episode_id();
  collector.next_env = static_cast<int>(saved.next_env());
  for (int i = 0; i < saved.envs_size(); ++i) {
    const state::EnvSlot& slot = saved.envs(i);
    Collector::EnvState& env = collector.envs.emplace_back();
    env.episode_seeds =
        RngFromProto(slot.episode_seeds(), "envs[" + std::to_string(i) + "].episode_seeds");
    env.episode_id = slot.episode_id();
    env.step_in_episode = slot.step_in_episode();
    env.train_return = slot.train_return();
    env.score = slot.score();
    env.obs.assign(slot.obs().begin(), slot.obs().end());
    if (slot.has_env_state()) env.env = slot.env_state();
    if (slot.has_episode()) {
      env.episode = Collector::EpisodeLog{
          slot.episode().seed(),
          std::vector<float>(slot.episode().actions().begin(), slot.episode().actions().end())};
    }
    for (uint32_t row = 0; row < slot.held().count(); ++row) {
      try {
        env.held.push_back(TransitionAt(slot.held(), static_cast<int>(row)));
      } catch (const std::invalid_argument& error) {
        throw std::invalid_argument("envs[" + std::to_string(i) + "].held: " + error.what());
      }
    }
  }
  return collector;
}

}  // namespace unthrottle::actors
