#include "learner/checkpoint_file.h"

#include <fcntl.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>

#include "common/run_protocol.h"

namespace unthrottle::learner {
namespace {

std::string ErrnoText() { return std::strerror(errno); }

// Writes all of `data` to a new file and flushes it to the disk.
void WriteDurably(const std::filesystem::path& path, const std::string& data) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw CheckpointError(path.string() + ": cannot create: " + ErrnoText());
  size_t written = 0;
  while (written < data.size()) {
    const ssize_t n = ::write(fd, data.data() + written, data.size() - written);
    if (n < 0) {
      if (errno == EINTR) continue;
      const std::string error = ErrnoText();
      ::close(fd);
      throw CheckpointError(path.string() + ": cannot write: " + error);
    }
    written += static_cast<size_t>(n);
  }
  if (::fsync(fd) != 0) {
    const std::string error = ErrnoText();
    ::close(fd);
    throw CheckpointError(path.string() + ": cannot flush: " + error);
  }
  if (::close(fd) != 0) throw CheckpointError(path.string() + ": cannot close: " + ErrnoText());
}

}  // namespace

void WriteCheckpointFile(const ckpt::Checkpoint& checkpoint, const std::filesystem::path& path) {
  std::string data;
  if (!checkpoint.SerializeToString(&data))
    throw CheckpointError(path.string() + ": checkpoint does not serialise");
  const std::filesystem::path folder =
      path.has_parent_path() ? path.parent_path() : std::filesystem::path(".");
  std::error_code error;
  std::filesystem::create_directories(folder, error);
  if (error) throw CheckpointError(folder.string() + ": cannot create folder: " + error.message());
  std::filesystem::path temporary = path;
  temporary += ".tmp-" + std::to_string(::getpid());
  try {
    WriteDurably(temporary, data);
  } catch (...) {
    std::filesystem::remove(temporary, error);
    throw;
  }
  if (::rename(temporary.c_str(), path.c_str()) != 0) {
    const std::string text = ErrnoText();
    std::filesystem::remove(temporary, error);
    throw CheckpointError(path.string() + ": cannot rename the written file into place: " + text);
  }
  // The rename itself is durable only once the folder is.
  const int dir = ::open(folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir >= 0) {
    ::fsync(dir);
    ::close(dir);
  }
}

ckpt::Checkpoint ReadCheckpointFile(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw CheckpointError(path.string() + ": cannot open checkpoint file");
  std::ostringstream data;
  data << in.rdbuf();
  if (in.bad()) throw CheckpointError(path.string() + ": cannot read checkpoint file");
  ckpt::Checkpoint checkpoint;
  if (!checkpoint.ParseFromString(data.str()))
    throw CheckpointError(path.string() + ": not a learner checkpoint (does not parse)");
  if (checkpoint.format_version() == 0)
    throw CheckpointError(path.string() + ": not a learner checkpoint (no format version)");
  return checkpoint;
}

msg::PolicyWeights ActingPolicy(const ckpt::Checkpoint& checkpoint) {
  static const std::string kActorPrefix = "actor.";
  msg::PolicyWeights weights;
  weights.set_version(checkpoint.updates());
  weights.set_obs_dim(checkpoint.obs_dim());
  weights.set_act_dim(checkpoint.act_dim());
  for (const msg::Tensor& tensor : checkpoint.parameters()) {
    if (tensor.name().compare(0, kActorPrefix.size(), kActorPrefix) != 0) continue;
    msg::Tensor* copy = weights.add_tensors();
    *copy = tensor;
    copy->set_name(tensor.name().substr(kActorPrefix.size()));
  }
  if (weights.tensors_size() == 0)
    throw std::invalid_argument("learner checkpoint has no actor.* parameters");
  return weights;
}

std::filesystem::path CheckpointFolder(const std::filesystem::path& run_dir) {
  return run_dir / "checkpoints";
}

std::filesystem::path CheckpointPath(const std::filesystem::path& run_dir, uint64_t k) {
  return CheckpointFolder(run_dir) / ("learner-" + std::to_string(k) + ".ckpt");
}

std::optional<uint64_t> CheckpointIndex(const std::filesystem::path& path) {
  const std::string name = path.filename().string();
  const std::string prefix = "learner-", suffix = ".ckpt";
  if (name.size() <= prefix.size() + suffix.size() || name.compare(0, prefix.size(), prefix) ||
      name.compare(name.size() - suffix.size(), suffix.size(), suffix))
    return std::nullopt;
  const std::string digits =
      name.substr(prefix.size(), name.size() - prefix.size() - suffix.size());
  if (digits.find_first_not_of("0123456789") != std::string::npos) return std::nullopt;
  return std::stoull(digits);
}

std::optional<std::filesystem::path> NewestCheckpoint(const std::filesystem::path& run_dir) {
  std::map<uint64_t, std::filesystem::path, std::greater<>> found;
  std::error_code error;
  const std::filesystem::path folder = CheckpointFolder(run_dir);
  if (!std::filesystem::is_directory(folder, error)) return std::nullopt;
  for (const auto& entry : std::filesystem::directory_iterator(folder, error))
    if (const std::optional<uint64_t> k = CheckpointIndex(entry.path())) found[*k] = entry.path();
  for (const auto& [k, path] : found) {
    try {
      ReadCheckpointFile(path);
      return path;
    } catch (const CheckpointError& failure) {
      spdlog::error("learner: skipping checkpoint {}: {}", path.string(), failure.what());
    }
  }
  return std::nullopt;
}

std::optional<ckpt::Checkpoint> LoadCheckpointToRestore(const std::filesystem::path& run_dir,
                                                        const config::RunConfig& config) {
  const std::optional<std::filesystem::path> newest = NewestCheckpoint(run_dir);
  if (!newest) {
    spdlog::warn("learner: restoring, but {} holds no checkpoint; starting afresh",
                 CheckpointFolder(run_dir).string());
    return std::nullopt;
  }
  ckpt::Checkpoint checkpoint = ReadCheckpointFile(*newest);
  if (checkpoint.config().run_id() != config.run_id())
    throw CheckpointError(newest->string() + ": a checkpoint of run " +
                          checkpoint.config().run_id() + ", not of " + config.run_id());
  if (checkpoint.request_index() == 0 && checkpoint.updates() > 0)
    checkpoint.set_request_index(CheckpointIndex(*newest).value_or(checkpoint.updates()));
  const uint64_t total_updates = RunProtocol(config).total_updates();
  if (checkpoint.request_index() > total_updates)
    throw CheckpointError(newest->string() + ": " + std::to_string(checkpoint.request_index()) +
                          " indices done, this run has only " + std::to_string(total_updates));
  spdlog::info("learner: restoring {} ({} indices done, {} env steps, {} snapshots to evaluate)",
               newest->string(), checkpoint.request_index(), checkpoint.env_steps(),
               checkpoint.unacknowledged_snapshots_size());
  return checkpoint;
}

ckpt::Checkpoint AssembleCheckpoint(const LearnerBackend& backend, const LearnerCore& core,
                                    const config::RunConfig& config) {
  ckpt::Checkpoint checkpoint = backend.SaveCheckpoint();
  checkpoint.set_env_steps(core.env_steps());
  checkpoint.set_request_index(core.done());
  for (const msg::EvalSnapshot* snapshot : core.UnacknowledgedSnapshots())
    *checkpoint.add_unacknowledged_snapshots() = *snapshot;
  *checkpoint.mutable_config() = config;
  return checkpoint;
}

bool CheckpointWriter::Write(const LearnerBackend& backend, const LearnerCore& core,
                             const config::RunConfig& config, bool force) {
  const uint64_t done = core.done();
  if (!force && written_at_ == done) return false;
  const std::filesystem::path path = CheckpointPath(run_dir_, done);
  try {
    WriteCheckpointFile(AssembleCheckpoint(backend, core, config), path);
  } catch (const CheckpointError& error) {
    ++failures_;
    spdlog::error("learner: {}", error.what());
    return false;
  }
  written_at_ = done;
  ++written_;
  spdlog::info("learner: checkpoint {}", path.string());
  return true;
}

}  // namespace unthrottle::learner
