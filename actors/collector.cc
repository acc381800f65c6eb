#include "actors/collector.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cstring>
#include <stdexcept>
#include <string>
#include <utility>

namespace unthrottle::actors {
namespace {

std::vector<std::unique_ptr<Env>> MakeEnvs(const config::RunConfig& config) {
  std::vector<std::unique_ptr<Env>> envs;
  for (int i = 0; i < config.actor().envs_per_actor(); ++i) envs.push_back(MakeEnv(config.env()));
  return envs;
}

EnvSpec CheckedSpec(const std::vector<std::unique_ptr<Env>>& envs,
                    const config::RunConfig& config) {
  if (envs.empty()) {
    throw std::invalid_argument("actor.envs_per_actor: must be positive (got " +
                                std::to_string(envs.size()) + ")");
  }
  const EnvSpec spec = envs.front()->spec();
  const config::EnvConfig& env = config.env();
  if ((env.has_obs_dim() && env.obs_dim() != spec.obs_dim) ||
      (env.has_act_dim() && env.act_dim() != spec.act_dim)) {
    throw std::invalid_argument(
        "env.obs_dim / env.act_dim: the config says " + std::to_string(env.obs_dim()) + " / " +
        std::to_string(env.act_dim()) + " but environment '" + spec.name + "' has " +
        std::to_string(spec.obs_dim) + " / " + std::to_string(spec.act_dim));
  }
  return spec;
}

BlameRule RuleFor(const config::ActorConfig& actor, const EnvSpec& spec) {
  BlameRule rule;
  rule.history = actor.blame_history();
  rule.a_on = actor.blame_a_on();
  rule.delta = actor.blame_delta();
  rule.has_failures = spec.has_failures;
  return rule;
}

}  // namespace

Collector::Collector(const config::RunConfig& config, uint32_t actor_id)
    : Collector(MakeEnvs(config), config, actor_id) {}

Collector::Collector(std::vector<std::unique_ptr<Env>> envs, const config::RunConfig& config,
                     uint32_t actor_id)
    : actor_id_(actor_id),
      spec_(CheckedSpec(envs, config)),
      policy_rng_(DeriveSeed(config.seed(), SeedRole::kActorPolicy, actor_id)),
      transition_(spec_.obs_dim, spec_.act_dim) {
  const int k = static_cast<int>(envs.size());
  const BlameRule rule = RuleFor(config.actor(), spec_);
  slots_.reserve(k);
  for (int i = 0; i < k; ++i) {
    if (envs[i]->spec().obs_dim != spec_.obs_dim || envs[i]->spec().act_dim != spec_.act_dim) {
      throw std::invalid_argument("Collector: environment " + std::to_string(i) +
                                  " has other spaces than environment 0");
    }
    slots_.push_back(Slot{std::move(envs[i]),
                          Rng(DeriveSeed(config.seed(), SeedRole::kEnvironment, actor_id, i)),
                          BlameWindow(spec_.obs_dim, spec_.act_dim, rule)});
  }
  obs_.resize(static_cast<size_t>(k) * spec_.obs_dim);
  noise_.resize(static_cast<size_t>(k) * spec_.act_dim);
  action_.resize(noise_.size());
  mean_action_.resize(noise_.size());
  // The episode logs grow with each step; cleared per episode, they keep their storage.
  for (Slot& slot : slots_)
    slot.episode.actions.reserve(static_cast<size_t>(std::max(spec_.max_episode_steps, 0)) *
                                 spec_.act_dim);
  for (int i = 0; i < k; ++i) StartEpisode(i);
}

int Collector::held() const {
  int held = 0;
  for (const Slot& slot : slots_) held += slot.window.held();
  return held;
}

void Collector::StartEpisode(int index) {
  Slot& slot = slots_[index];
  slot.episode.seed = slot.episode_seeds.NextU64();
  slot.episode.actions.clear();
  slot.env->Reset(slot.episode.seed, &obs_[static_cast<size_t>(index) * spec_.obs_dim]);
  slot.episode_id = next_episode_id_++;
  slot.step_in_episode = 0;
  slot.train_return = 0;
  slot.score = 0;
}

void Collector::Step(EigenPolicy& policy, int count, int uniform, msg::TransitionBatch& out,
                     std::vector<msg::EpisodeSummary>& ended) {
  const int k = num_envs();
  if (count < 1 || count > k || uniform < 0 || uniform > count) {
    throw std::invalid_argument("Collector::Step: count " + std::to_string(count) +
                                " and uniform " + std::to_string(uniform) +
                                " must satisfy 1 <= count <= " + std::to_string(k) +
                                " and 0 <= uniform <= count");
  }
  if (policy.obs_dim() != spec_.obs_dim || policy.act_dim() != spec_.act_dim) {
    throw std::invalid_argument("policy version " + std::to_string(policy.version()) +
                                " has obs_dim/act_dim " + std::to_string(policy.obs_dim()) + "/" +
                                std::to_string(policy.act_dim()) + " but environment '" +
                                spec_.name + "' has " + std::to_string(spec_.obs_dim) + "/" +
                                std::to_string(spec_.act_dim));
  }
  ended.clear();
  const int obs_dim = spec_.obs_dim, act_dim = spec_.act_dim;

  // Noise first, in stepping order, so the draws do not depend on the policy's outputs.
  for (int j = 0; j < count; ++j) {
    float* row = &noise_[static_cast<size_t>((next_env_ + j) % k) * act_dim];
    for (int d = 0; d < act_dim; ++d) {
      row[d] =
          static_cast<float>(j < uniform ? policy_rng_.Uniform(-1.0, 1.0) : policy_rng_.Normal());
    }
  }
  policy.Act(obs_.data(), k, noise_.data(), action_.data(), mean_action_.data());

  for (int j = 0; j < count; ++j) {
    const int i = (next_env_ + j) % k;
    Slot& slot = slots_[i];
    float* obs = &obs_[static_cast<size_t>(i) * obs_dim];
    const size_t act_at = static_cast<size_t>(i) * act_dim;
    std::copy(obs, obs + obs_dim, transition_.obs.begin());
    // Warm-up acts with the uniform draw itself; the policy's mean is still recorded.
    const float* action = j < uniform ? &noise_[act_at] : &action_[act_at];
    std::copy(action, action + act_dim, transition_.action.begin());
    std::copy(&mean_action_[act_at], &mean_action_[act_at] + act_dim,
              transition_.mean_action.begin());

    const StepResult result = slot.env->Step(action, transition_.next_obs.data());
    slot.episode.actions.insert(slot.episode.actions.end(), action, action + act_dim);
    ++steps_;
    transition_.reward = result.reward;
    transition_.terminated = result.terminated;
    transition_.truncated = result.truncated;
    transition_.env_index = static_cast<uint32_t>(i);
    transition_.episode_id = slot.episode_id;
    transition_.step_in_episode = slot.step_in_episode;
    transition_.policy_version = policy.version();
    slot.window.Add(transition_, out);
    slot.train_return += result.reward;
    slot.score += result.score;
    ++slot.step_in_episode;

    if (result.terminated || result.truncated) {
      slot.window.Flush(result.failure, out);
      msg::EpisodeSummary& summary = ended.emplace_back();
      summary.set_actor_id(actor_id_);
      summary.set_env_index(static_cast<uint32_t>(i));
      summary.set_episode_id(slot.episode_id);
      summary.set_length(slot.step_in_episode);
      summary.set_train_return(slot.train_return);
      summary.set_score(slot.score);
      summary.set_terminated(result.terminated);
      summary.set_truncated(result.truncated);
      summary.set_failure(result.failure);
      summary.set_policy_version(policy.version());
      summary.set_total_steps(steps_);
      StartEpisode(i);
    } else {
      std::copy(transition_.next_obs.begin(), transition_.next_obs.end(), obs);
    }
  }
  next_env_ = (next_env_ + count) % k;
}

void Collector::ReleaseHeld(msg::TransitionBatch& out) {
  for (Slot& slot : slots_) slot.window.Flush(msg::FAILURE_NONE, out);
}

Collector::State Collector::SaveState() const {
  State state;
  state.steps = steps_;
  state.policy_rng = policy_rng_.state();
  state.next_episode_id = next_episode_id_;
  state.next_env = next_env_;
  const size_t obs_dim = static_cast<size_t>(spec_.obs_dim);
  for (size_t i = 0; i < slots_.size(); ++i) {
    const Slot& slot = slots_[i];
    EnvState& env = state.envs.emplace_back();
    env.episode_seeds = slot.episode_seeds.state();
    env.episode_id = slot.episode_id;
    env.step_in_episode = slot.step_in_episode;
    env.train_return = slot.train_return;
    env.score = slot.score;
    env.obs.assign(obs_.begin() + i * obs_dim, obs_.begin() + (i + 1) * obs_dim);
    env.env = slot.env->SaveState();
    if (!env.env) env.episode = slot.episode;
    env.held = slot.window.Held();
  }
  return state;
}

int Collector::RestoreState(const State& state, msg::TransitionBatch& released) {
  const int k = num_envs();
  if (static_cast<int>(state.envs.size()) != k) {
    throw std::invalid_argument("Collector::RestoreState: the state has " +
                                std::to_string(state.envs.size()) + " environments, this actor " +
                                std::to_string(k));
  }
  if (state.next_env < 0 || state.next_env >= k) {
    throw std::invalid_argument("Collector::RestoreState: next_env " +
                                std::to_string(state.next_env) + " outside [0, " +
                                std::to_string(k) + ")");
  }
  for (int i = 0; i < k; ++i) {
    const EnvState& env = state.envs[i];
    if (static_cast<int>(env.obs.size()) != spec_.obs_dim) {
      throw std::invalid_argument("Collector::RestoreState: an observation of " +
                                  std::to_string(env.obs.size()) + " floats, '" + spec_.name +
                                  "' has " + std::to_string(spec_.obs_dim));
    }
    if (const std::string problem = slots_[i].window.HeldProblem(env.held); !problem.empty()) {
      throw std::invalid_argument("Collector::RestoreState: environment " + std::to_string(i) +
                                  ": " + problem);
    }
  }
  steps_ = state.steps;
  policy_rng_ = Rng(state.policy_rng);
  next_episode_id_ = state.next_episode_id;
  next_env_ = state.next_env;
  int fresh = 0;
  for (int i = 0; i < k; ++i) {
    Slot& slot = slots_[i];
    const EnvState& env = state.envs[i];
    slot.episode_seeds = Rng(env.episode_seeds);
    slot.window.Hold(env.held);
    if (!ContinueEpisode(i, env)) {
      // Its held transitions end with the episode, cut short.
      slot.window.Flush(msg::FAILURE_NONE, released);
      StartEpisode(i);
      ++fresh;
      continue;
    }
    slot.episode_id = env.episode_id;
    slot.step_in_episode = env.step_in_episode;
    slot.train_return = env.train_return;
    slot.score = env.score;
    std::copy(env.obs.begin(), env.obs.end(),
              obs_.begin() + static_cast<size_t>(i) * spec_.obs_dim);
  }
  return fresh;
}

bool Collector::ContinueEpisode(int index, const EnvState& env) {
  Slot& slot = slots_[index];
  if (env.env) {
    try {
      slot.env->RestoreState(*env.env);
    } catch (const std::exception&) {
      return false;
    }
    slot.episode.actions.clear();  // not saved: the environment saves its own state
    return true;
  }
  if (!env.episode) return false;
  const size_t act_dim = static_cast<size_t>(spec_.act_dim);
  const std::vector<float>& actions = env.episode->actions;
  const std::string which = "actor " + std::to_string(actor_id_) + ", environment " +
                            std::to_string(index) + " ('" + spec_.name + "'), episode " +
                            std::to_string(env.episode_id);
  if (actions.size() != static_cast<size_t>(env.step_in_episode) * act_dim) {
    spdlog::warn(
        "{}: the saved episode has {} action values for {} steps; starting a fresh "
        "episode",
        which, actions.size(), env.step_in_episode);
    return false;
  }
  // Simulated again into the scratch of transition_, which Step overwrites anyway.
  float* obs = transition_.next_obs.data();
  slot.env->Reset(env.episode->seed, obs);
  for (uint32_t t = 0; t < env.step_in_episode; ++t) {
    const StepResult result = slot.env->Step(&actions[t * act_dim], obs);
    if (result.terminated || result.truncated) {
      spdlog::warn(
          "{}: simulated again from its seed and saved actions, the episode ends at "
          "step {} of {}: the environment is not deterministic; starting a fresh "
          "episode",
          which, t + 1, env.step_in_episode);
      return false;
    }
  }
  if (std::memcmp(obs, env.obs.data(), env.obs.size() * sizeof(float)) != 0) {
    spdlog::warn(
        "{}: simulated again from its seed and {} saved actions, the episode does not "
        "reach the saved observation: the environment is not deterministic; starting "
        "a fresh episode",
        which, env.step_in_episode);
    return false;
  }
  slot.episode = *env.episode;
  return true;
}

}  // namespace unthrottle::actors
