#pragma once
// A run's folder: what it did (config as used, seed, versions) beside its results.
//
//   <run_dir>/config.txtpb   the resolved configuration, every default filled in
//   <run_dir>/run_info.txt   run id, seed, mode, host, start time, versions of everything
//   <run_dir>/curve.csv      written by the evaluator
//   <run_dir>/checkpoints/   written by the learner
//   <run_dir>/logs/          one log per role in process mode

#include <filesystem>
#include <string>

#include "unthrottle/config.pb.h"

namespace unthrottle::deploy {

// Fills in what the roles need but a user does not write: a run id when empty, and the
// environment's spaces (env.obs_dim / env.act_dim). Throws ConfigError on inconsistency.
config::RunConfig ResolveRunConfig(config::RunConfig config);

// A fresh run id: "<env>-s<seed>-<yyyymmdd-hhmmss>-<pid>-<counter>".
std::string NewRunId(const config::RunConfig& config);

// Creates the folder and writes config.txtpb and run_info.txt. Throws std::runtime_error
// naming the path when it cannot.
void PrepareRunFolder(const config::RunConfig& resolved, const std::filesystem::path& run_dir);

// Versions of the project and its dependencies, one "name: version" per line.
std::string VersionReport();

}  // namespace unthrottle::deploy
