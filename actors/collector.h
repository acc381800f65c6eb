#pragma once
// The K environments of one actor, stepped together (EnvPool's engine): one batched policy
// evaluation per step for all of them, each environment's blame window, episode bookkeeping
// and the actor's collection randomness. No wire and no clocks: the actor service decides
// when to step and how many; this decides what a step does.
//
// Randomness (docs/ARCHITECTURE.md "Seeds and determinism"):
// - warm-up actions and policy noise from Rng(DeriveSeed(seed, kActorPolicy, actor_id)), drawn
//   per stepped environment in stepping order, act_dim values each (uniform or normal);
// - the episode seeds of environment i from Rng(DeriveSeed(seed, kEnvironment, actor_id, i)),
//   one NextU64 per episode.
// So the same seed, config and sequence of Step arguments and policies give the same
// transitions, bit for bit.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "actors/blame_window.h"
#include "actors/env.h"
#include "actors/policy/eigen_policy.h"
#include "actors/transition.h"
#include "common/seeding.h"
#include "unthrottle/config.pb.h"
#include "unthrottle/messages.pb.h"

namespace unthrottle::actors {

class Collector {
 public:
  // actor.envs_per_actor environments of config.env (MakeEnv), each reset to its first
  // episode. Throws std::invalid_argument on an unknown environment or one whose spaces
  // disagree with config.env.obs_dim / act_dim where those are set.
  Collector(const config::RunConfig& config, uint32_t actor_id);
  // The same with environments made by the caller (one spec for all), e.g. in tests.
  Collector(std::vector<std::unique_ptr<Env>> envs, const config::RunConfig& config,
            uint32_t actor_id);

  const EnvSpec& spec() const { return spec_; }
  int num_envs() const { return static_cast<int>(slots_.size()); }
  // Environment steps taken, counting from ResumeAt's value.
  uint64_t steps() const { return steps_; }
  // Transitions held back in blame windows, over all environments.
  int held() const;

  // A restarted actor: its earlier `steps` are already in the replay table, so the count
  // (TransitionBatch.actor_steps, EpisodeSummary.total_steps) goes on from there.
  void ResumeAt(uint64_t steps) { steps_ = steps; }

  // Steps `count` (1..K) environments one step each: round-robin, starting where the last
  // step stopped, so a step of fewer than K (credit left < K) does not favour low indices.
  // `policy` is evaluated once for all K current observations; each stepped environment
  // records its mean action tanh(mu) and version. The first `uniform` (0..count) of the
  // stepped environments act uniformly in [-1, 1]^A (warm-up), the others sample
  // tanh(mu + std * noise). Appends the transitions that leave the blame windows to `out`
  // and writes the summaries of the episodes that ended into `ended` (cleared first); an
  // environment whose episode ended starts its next one. Throws std::invalid_argument on
  // bad counts or a policy of other spaces.
  void Step(EigenPolicy& policy, int count, int uniform, msg::TransitionBatch& out,
            std::vector<msg::EpisodeSummary>& ended);

  // Empties every blame window into `out` with blame 0 (episodes cut short when the run
  // ends; they did not fail). Their episodes go on if stepped again.
  void ReleaseHeld(msg::TransitionBatch& out);

  // Resuming a run: everything the next Step depends on besides the policy and its
  // arguments. Per environment: its seed stream, episode bookkeeping, current observation,
  // the blame window's held transitions and the running episode: its Env::SaveState where
  // the environment can save it, else the episode's reset seed and the actions applied so
  // far, from which RestoreState simulates the episode again (an environment is
  // deterministic given its seed and actions; drive: at most max_episode_steps x act_dim
  // floats).
  struct EpisodeLog {
    uint64_t seed = 0;           // the running episode's Env::Reset seed
    std::vector<float> actions;  // step_in_episode x act_dim, the actions applied
  };
  struct EnvState {
    Rng::State episode_seeds;
    uint64_t episode_id = 0;
    uint32_t step_in_episode = 0;
    double train_return = 0;
    double score = 0;
    std::vector<float> obs;             // obs_dim floats
    std::optional<std::string> env;     // nullopt: the environment cannot save its episode
    std::optional<EpisodeLog> episode;  // set where `env` is not (nullopt in older states)
    std::vector<Transition> held;       // the blame window's, oldest first
  };
  struct State {
    uint64_t steps = 0;  // taken: those sent and those held in the windows
    Rng::State policy_rng;
    uint64_t next_episode_id = 0;
    int next_env = 0;
    std::vector<EnvState> envs;
  };
  // Held transitions are part of the state: a resumed collector sends them when and as the
  // uninterrupted one would have.
  State SaveState() const;
  // Continues from what SaveState of a collector of the same config and actor returned: the
  // next Steps give what the saved collector's would have, bit for bit. An environment whose
  // episode cannot be continued (no saved episode, RestoreState refuses it, or simulating
  // the saved actions from the seed does not end in the saved observation: the environment
  // is not deterministic; logged as a warning) starts its next episode (from its restored
  // seed stream) instead, and that episode's held transitions go to `released` with blame 0
  // (cut short, as at the end of a run); returns how many environments did. Throws
  // std::invalid_argument, with nothing changed, when the number of environments, the
  // observation size, next_env or the held transitions do not fit. Cost: the saved episodes'
  // steps, simulated again (drive: up to max_episode_steps per environment).
  int RestoreState(const State& state, msg::TransitionBatch& released);

 private:
  struct Slot {
    std::unique_ptr<Env> env;
    Rng episode_seeds;
    BlameWindow window;
    uint64_t episode_id = 0;
    uint32_t step_in_episode = 0;
    double train_return = 0;
    double score = 0;
    EpisodeLog episode{};  // the running episode's seed and actions
  };

  void StartEpisode(int index);
  // Continues environment `index`'s episode from `env` (env.env or env.episode); false when
  // it cannot (the environment is then in an undefined episode: StartEpisode).
  bool ContinueEpisode(int index, const EnvState& env);

  uint32_t actor_id_;
  EnvSpec spec_;
  Rng policy_rng_;
  std::vector<Slot> slots_;
  uint64_t next_episode_id_ = 0;  // this actor's episodes, numbered in the order they start
  uint64_t steps_ = 0;
  int next_env_ = 0;  // where the next step's round-robin starts
  // K x obs_dim current observations and K x act_dim policy outputs, row-major.
  std::vector<float> obs_, noise_, action_, mean_action_;
  Transition transition_;
};

}  // namespace unthrottle::actors
