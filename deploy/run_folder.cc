#include "deploy/run_folder.h"

#include <dds/version.h>
#include <google/protobuf/stubs/common.h>
#include <torch/version.h>
#include <unistd.h>

#include <Eigen/Core>
#include <atomic>
#include <chrono>
#include <fstream>
#include <iomanip>
#include <sstream>

#include "actors/actor_state_file.h"
#include "actors/env.h"
#include "common/run_config.h"
#include "common/time_text.h"
#include "deploy/curve_file.h"
#include "git_commit.h"  // generated: deploy/git_commit.cmake
#include "learner/checkpoint_file.h"
#include "replay/snapshot.h"

namespace unthrottle::deploy {
namespace {

void WriteFile(const std::filesystem::path& path, const std::string& content) {
  std::ofstream out(path);
  out << content;
  if (!out) throw std::runtime_error(path.string() + ": cannot write");
}

}  // namespace

std::string NewRunId(const config::RunConfig& config) {
  static std::atomic<int> counter{0};
  std::ostringstream id;
  id << config.env().name() << "-s" << config.seed() << "-" << LocalTimeText("%Y%m%d-%H%M%S") << "-"
     << getpid() << "-" << counter++;
  return id.str();
}

config::RunConfig ResolveRunConfig(config::RunConfig config) {
  if (config.run_id().empty()) config.set_run_id(NewRunId(config));
  const auto env = actors::MakeEnv(config.env());
  const auto& spec = env->spec();
  if (config.env().has_obs_dim() && config.env().obs_dim() != spec.obs_dim)
    throw ConfigError("env.obs_dim: " + std::to_string(config.env().obs_dim()) + " given, but " +
                      spec.name + " has " + std::to_string(spec.obs_dim));
  if (config.env().has_act_dim() && config.env().act_dim() != spec.act_dim)
    throw ConfigError("env.act_dim: " + std::to_string(config.env().act_dim()) + " given, but " +
                      spec.name + " has " + std::to_string(spec.act_dim));
  config.mutable_env()->set_obs_dim(spec.obs_dim);
  config.mutable_env()->set_act_dim(spec.act_dim);
  ValidateRunConfig(config);
  return config;
}

std::string VersionReport() {
  std::ostringstream out;
  out << "unthrottle: " << UNTHROTTLE_VERSION << " (" << UNTHROTTLE_GIT_COMMIT << ")\n"
      << "compiler: " << __VERSION__ << "\n"
      << "libtorch: " << TORCH_VERSION << "\n"
      << "cyclonedds: " << DDS_VERSION << "\n"
      << "protobuf: " << google::protobuf::internal::VersionString(GOOGLE_PROTOBUF_VERSION) << "\n"
      << "eigen: " << EIGEN_WORLD_VERSION << "." << EIGEN_MAJOR_VERSION << "."
      << EIGEN_MINOR_VERSION << "\n";
  return out.str();
}

void PrepareRunFolder(const config::RunConfig& resolved, const std::filesystem::path& run_dir,
                      const std::string& learner_threads) {
  std::error_code error;
  for (const char* earlier : {"curve.csv", "stats.jsonl", "faults.txt", "logs", "checkpoints",
                              "replay_snapshots", "actor_state", "tb"}) {
    std::filesystem::remove_all(run_dir / earlier, error);
    if (error)
      throw std::runtime_error((run_dir / earlier).string() +
                               ": cannot remove what an earlier run left: " + error.message());
  }
  std::filesystem::create_directories(run_dir / "logs", error);
  if (error)
    throw std::runtime_error(run_dir.string() + ": cannot create run folder: " + error.message());
  WriteFile(run_dir / "config.txtpb", FormatRunConfig(resolved));
  char host[256] = {};
  gethostname(host, sizeof(host) - 1);
  std::ostringstream info;
  info << "run_id: " << resolved.run_id() << "\n"
       << "seed: " << resolved.seed() << "\n"
       << "mode: " << resolved.mode() << "\n"
       << "host: " << host << "\n"
       << "started: " << LocalTimeText("%Y-%m-%dT%H:%M:%S%z") << "\n";
  if (!learner_threads.empty()) info << "learner_threads: " << learner_threads << "\n";
  info << VersionReport();
  WriteFile(run_dir / "run_info.txt", info.str());
}

config::RunConfig LoadRunForResume(const std::filesystem::path& run_dir) {
  const std::filesystem::path config_path = run_dir / "config.txtpb";
  std::error_code error;
  if (!std::filesystem::exists(config_path, error))
    throw ConfigError(config_path.string() + ": no run to resume here (no config.txtpb)");
  config::RunConfig config = LoadRunConfig(config_path.string());
  if (config.run_id().empty() || !config.env().has_obs_dim() || !config.env().has_act_dim())
    throw ConfigError(config_path.string() +
                      ": run_id, env.obs_dim and env.act_dim must be set (it is not the "
                      "config.txtpb `unthrottle run` writes)");
  config = ResolveRunConfig(std::move(config));

  const std::optional<std::filesystem::path> checkpoint = learner::NewestCheckpoint(run_dir);
  if (checkpoint) {
    const ckpt::Checkpoint read = learner::ReadCheckpointFile(*checkpoint);
    if (read.config().run_id() != config.run_id())
      throw std::runtime_error(checkpoint->string() + ": a checkpoint of run " +
                               read.config().run_id() + ", not of " + config.run_id());
  }
  if (!HoldsSavedState(run_dir))
    throw std::runtime_error(run_dir.string() +
                             ": nothing to resume from (no learner checkpoint, no complete "
                             "replay snapshot)");
  if (FinalEvaluation(run_dir))
    throw std::runtime_error(run_dir.string() + ": run " + config.run_id() +
                             " is complete (its curve has the final evaluation)");
  return config;
}

bool HoldsSavedState(const std::filesystem::path& run_dir) {
  return learner::NewestCheckpoint(run_dir).has_value() ||
         !replay::CompleteSnapshots(replay::SnapshotsDir(run_dir)).empty();
}

std::optional<msg::EvalResult> FinalEvaluation(const std::filesystem::path& run_dir) {
  const Curve curve = ReadCurve(run_dir / "curve.csv");
  for (auto row = curve.rows.rbegin(); row != curve.rows.rend(); ++row)
    if (row->final()) return *row;
  return std::nullopt;
}

std::string DescribeResumeState(const config::RunConfig& config,
                                const std::filesystem::path& run_dir) {
  std::ostringstream out;
  if (const auto checkpoint = learner::NewestCheckpoint(run_dir)) {
    const ckpt::Checkpoint read = learner::ReadCheckpointFile(*checkpoint);
    out << "learner " << checkpoint->filename().string() << " (" << read.request_index()
        << " updates, " << read.env_steps() << " env steps)";
  } else {
    out << "learner from the start";
  }
  const auto snapshots = replay::CompleteSnapshots(replay::SnapshotsDir(run_dir));
  out << "; replay "
      << (snapshots.empty() ? std::string("empty") : snapshots.front().filename().string());
  for (int actor = 0; actor < config.actor().num_actors(); ++actor) {
    out << "; actor " << actor << " ";
    try {
      const auto saved = actors::ReadActorState(actors::ActorStatePath(run_dir, actor));
      if (saved)
        out << "at " << saved->steps() << " steps (cut " << saved->cut_update() << ")";
      else
        out << "from the replay";
    } catch (const std::runtime_error&) {
      out << "from the replay (its saved state does not read)";
    }
  }
  out << "; curve " << ReadCurve(run_dir / "curve.csv").rows.size() << " rows";
  return out.str();
}

namespace {

void AppendRunInfo(const std::filesystem::path& run_dir, const std::string& line) {
  std::ofstream out(run_dir / "run_info.txt", std::ios::app);
  out << line << "\n";
  if (!out) throw std::runtime_error((run_dir / "run_info.txt").string() + ": cannot write");
}

constexpr char kLaunchWallKey[] = "launch_wall_s: ";

}  // namespace

void NoteResume(const std::filesystem::path& run_dir) {
  AppendRunInfo(run_dir, "resumed: " + LocalTimeText("%Y-%m-%dT%H:%M:%S%z"));
}

void NoteLaunchEnd(const std::filesystem::path& run_dir, double wall_s, const std::string& how) {
  std::ostringstream line;
  line << kLaunchWallKey << std::fixed << std::setprecision(1) << wall_s << " " << how;
  AppendRunInfo(run_dir, line.str());
}

double RecordedWallSeconds(const std::filesystem::path& run_dir) {
  std::ifstream in(run_dir / "run_info.txt");
  double total = 0;
  for (std::string line; std::getline(in, line);)
    if (line.rfind(kLaunchWallKey, 0) == 0)
      total += std::stod(line.substr(sizeof(kLaunchWallKey) - 1));
  return total;
}

}  // namespace unthrottle::deploy
