#include "deploy/run_folder.h"

#include <dds/version.h>
#include <google/protobuf/stubs/common.h>
#include <torch/version.h>
#include <unistd.h>

#include <Eigen/Core>
#include <atomic>
#include <chrono>
#include <ctime>
#include <fstream>
#include <sstream>

#include "actors/env.h"
#include "common/run_config.h"

namespace unthrottle::deploy {
namespace {

std::string Timestamp(const char* format) {
  const std::time_t now = std::time(nullptr);
  std::tm local{};
  localtime_r(&now, &local);
  char text[64];
  std::strftime(text, sizeof(text), format, &local);
  return text;
}

void WriteFile(const std::filesystem::path& path, const std::string& content) {
  std::ofstream out(path);
  out << content;
  if (!out) throw std::runtime_error(path.string() + ": cannot write");
}

}  // namespace

std::string NewRunId(const config::RunConfig& config) {
  static std::atomic<int> counter{0};
  std::ostringstream id;
  id << config.env().name() << "-s" << config.seed() << "-" << Timestamp("%Y%m%d-%H%M%S") << "-"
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

void PrepareRunFolder(const config::RunConfig& resolved, const std::filesystem::path& run_dir) {
  std::error_code error;
  std::filesystem::create_directories(run_dir / "logs", error);
  if (error) throw std::runtime_error(run_dir.string() + ": cannot create run folder: " + error.message());
  WriteFile(run_dir / "config.txtpb", FormatRunConfig(resolved));
  char host[256] = {};
  gethostname(host, sizeof(host) - 1);
  std::ostringstream info;
  info << "run_id: " << resolved.run_id() << "\n"
       << "seed: " << resolved.seed() << "\n"
       << "mode: " << resolved.mode() << "\n"
       << "host: " << host << "\n"
       << "started: " << Timestamp("%Y-%m-%dT%H:%M:%S%z") << "\n"
       << VersionReport();
  WriteFile(run_dir / "run_info.txt", info.str());
}

}  // namespace unthrottle::deploy
