#pragma once
// The run configuration: a protobuf message read from text format (config.proto), checked
// for consistency, with every error naming the file, the line and the field.

#include <chrono>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "unthrottle/config.pb.h"

namespace unthrottle {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Reads and validates a text-format RunConfig. Throws ConfigError "path:line:column: ...".
config::RunConfig LoadRunConfig(const std::string& path);

// Parses and validates text; `source` names it in errors (a path, "<command line>"). A field
// under a name that has moved (the flat env.pendulum_g, env.python_* of configs from before
// each environment had its own message) is an error that gives the new name.
config::RunConfig ParseRunConfig(const std::string& text, const std::string& source);

// Applies "field.path=value" overrides (e.g. "sac.batch_size=128", "sac.hidden=[32, 32]")
// on top of `config`, then validates. Throws ConfigError naming the override (and the new
// name of a field that has moved).
void ApplyOverrides(const std::vector<std::string>& overrides, config::RunConfig& config);

// Throws ConfigError naming the first inconsistent field ("sac.batch_size: ...").
void ValidateRunConfig(const config::RunConfig& config);

// A field that breaks a rule: its path and what is wrong with it.
struct FieldProblem {
  std::string path;     // "sac.batch_size"
  std::string message;  // "must be positive (got 0)"
};

// The first sac.* field that breaks a rule, nullopt when none: the one statement of those
// rules, used by ValidateRunConfig and by the learner's ResolveSacParams (which adds the
// rules that need the environment's act_dim).
std::optional<FieldProblem> FindSacProblem(const config::SacConfig& sac);

// In mode "serial", the first lockstep setting with another value (one actor, ratio 1,
// lead 1, lag 0); nullopt otherwise. Part of ValidateRunConfig.
std::optional<FieldProblem> FindSerialProblem(const config::RunConfig& config);

// Text format of the config with every default filled in, as printed into each run folder.
std::string FormatRunConfig(const config::RunConfig& config);

// The machine's online cores (at least 1).
int MachineCores();

// Replaces sac.num_threads = 0 (auto) by the learner's share of this machine when
// `parallel_runs` runs share it: floor(MachineCores() / parallel_runs), at least 1, for the
// eigen backend; 1 for torch and in serial mode (one thread). Returns how the value in force was chosen, for run_info.txt
// ("2 (auto: 2 cores, 1 run at a time)" or "3 (sac.num_threads)").
std::string ResolveLearnerThreads(config::RunConfig& config, int parallel_runs);

// The hidden sizes in force: sac.hidden, or [64, 64] when empty.
std::vector<int> HiddenSizes(const config::SacConfig& sac);

// dds.replay_learner_lost_after_s as a duration: the silence after which the replay takes the
// learner for lost, and the learner and the actors the replay.
std::chrono::steady_clock::duration ReplayLearnerLostAfter(const config::RunConfig& config);

}  // namespace unthrottle
