#pragma once
// The environment interface: a small class with Reset, Step and a spec of its spaces
// (EnvPool's shape). The vectorised actor and the evaluator never change when one is added.

#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include "unthrottle/config.pb.h"
#include "unthrottle/messages.pb.h"

namespace unthrottle::actors {

struct EnvSpec {
  std::string name;
  int obs_dim = 0;
  int act_dim = 0;
  int max_episode_steps = 0;
  // Whether episodes can fail (crash, out of road); without failures every transition
  // carries blame 1 (docs/ALGORITHM.md section 3).
  bool has_failures = false;
};

struct StepResult {
  float reward = 0;  // the training reward
  double score = 0;  // the step's share of the reported (unshaped) score
  bool terminated = false;
  bool truncated = false;  // the step limit; bootstraps
  msg::FailureKind failure = msg::FAILURE_NONE;
};

class Env {
 public:
  virtual ~Env() = default;
  virtual const EnvSpec& spec() const = 0;
  // Starts an episode drawn from the training distribution with this seed; writes the
  // first observation (obs_dim floats).
  virtual void Reset(uint64_t seed, float* obs) = 0;
  // Applies an action in [-1, 1]^act_dim (clipped by the environment) and writes the next
  // observation. Undefined after a terminated or truncated step until Reset.
  virtual StepResult Step(const float* action, float* next_obs) = 0;

  // The fixed evaluation set (docs/TOY.md: the 44-start grid): its size, and a reset to its
  // `index`-th start.
  virtual int EvaluationEpisodes() const = 0;
  virtual void ResetEvaluation(int index, float* obs) = 0;

  // Resuming a run (`unthrottle run --resume`): the running episode's state as bytes, such
  // that RestoreState on an environment made from the same config continues it exactly (the
  // same next observations, rewards and ends for the same actions). nullopt when this
  // environment cannot (the default): a resumed actor then continues the episode by Reset
  // with its seed and Step through the actions applied so far, which is exact when the
  // environment is deterministic given (seed, actions), as every environment should be
  // (docs/ARCHITECTURE.md "Seeds and determinism"). When the simulated episode does not reach
  // the saved observation, the actor warns and starts a fresh episode in its place, with the
  // next seed of that environment's stream.
  virtual std::optional<std::string> SaveState() const { return std::nullopt; }
  // Continues the episode SaveState described. Throws std::invalid_argument when `state` is
  // not what SaveState of this kind of environment writes (the environment is then
  // unchanged), std::logic_error when the environment cannot restore at all.
  virtual void RestoreState(const std::string& state) {
    throw std::logic_error(spec().name + ": cannot restore an episode's state");
  }
};

// The environment named by config.name; throws std::invalid_argument naming an unknown one.
std::unique_ptr<Env> MakeEnv(const config::EnvConfig& config);

}  // namespace unthrottle::actors
