#pragma once
// Small toy runs for the launcher's tests: real roles, real DDS, small budgets.

#include <gtest/gtest.h>
#include <sys/types.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "unthrottle/checkpoint.pb.h"
#include "unthrottle/config.pb.h"

namespace unthrottle::deploy::testing {

// A lockstep toy run of `steps` steps, small enough for a test.
inline config::RunConfig SmallToyRun(uint64_t seed, int64_t steps, const std::string& mode) {
  config::RunConfig config;
  config.set_seed(seed);
  config.set_total_steps(steps);
  config.set_mode(mode);
  config.mutable_env()->set_name("double_integrator");
  config.mutable_replay()->set_learning_starts(300);
  config.mutable_replay()->set_capacity(10000);
  config.mutable_eval()->set_eval_every(400);
  config.mutable_sac()->add_hidden(32);
  config.mutable_sac()->add_hidden(32);
  config.mutable_sac()->set_batch_size(64);
  return config;
}

// A short lockstep drive run (bypass arm): 300-step episodes, two evaluation scenarios,
// learning_starts 400 (above what the blame windows hold back), hidden [width, width].
inline config::RunConfig SmallDriveRun(int64_t steps, int64_t eval_every, int width) {
  config::RunConfig config;
  config.set_seed(3);
  config.set_total_steps(steps);
  config.mutable_env()->set_name("drive");
  config.mutable_env()->mutable_drive()->set_horizon(300);
  config.mutable_env()->mutable_drive()->set_eval_num_scenarios(2);
  config.mutable_replay()->set_learning_starts(400);
  config.mutable_eval()->set_eval_every(eval_every);
  config.mutable_sac()->add_hidden(width);
  config.mutable_sac()->add_hidden(width);
  config.mutable_sac()->set_bypass_off(false);
  return config;
}

// The pid of the running role process of the run in `run_dir` whose executable is
// `executable` ("unthrottle-learner") and whose arguments include the consecutive `arguments`
// (e.g. {"--actor-id", "1"}), or -1.
inline pid_t FindRole(const std::filesystem::path& run_dir, const std::string& executable,
                      const std::vector<std::string>& arguments = {}) {
  std::string wanted;
  for (const std::string& argument : arguments) wanted += std::string(1, '\0') + argument;
  for (const auto& entry : std::filesystem::directory_iterator("/proc")) {
    const std::string name = entry.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::ifstream in(entry.path() / "cmdline");
    std::string cmdline((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    // argv[0] is the executable's path; arguments are NUL-separated.
    const std::string program = cmdline.substr(0, cmdline.find('\0'));
    if (std::filesystem::path(program).filename() == executable &&
        cmdline.find(run_dir.string()) != std::string::npos &&
        cmdline.find(wanted + std::string(1, '\0')) != std::string::npos)
      return static_cast<pid_t>(std::stol(name));
  }
  return -1;
}

// The learner's parameters, log_alpha and update count agree bit for bit.
inline void ExpectSameParameters(const ckpt::Checkpoint& a, const ckpt::Checkpoint& b) {
  ASSERT_EQ(a.parameters_size(), b.parameters_size());
  for (int i = 0; i < a.parameters_size(); ++i) {
    EXPECT_EQ(a.parameters(i).name(), b.parameters(i).name());
    EXPECT_EQ(a.parameters(i).SerializeAsString(), b.parameters(i).SerializeAsString())
        << "parameter " << a.parameters(i).name() << " differs";
  }
  EXPECT_EQ(a.log_alpha(), b.log_alpha());
  EXPECT_EQ(a.updates(), b.updates());
}

inline std::string ReadFile(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// A fresh folder under the system's temp dir, removed with the object.
class TempDir {
 public:
  explicit TempDir(const std::string& name)
      : path_(std::filesystem::temp_directory_path() /
              (name + "-" + std::to_string(::getpid()) + "-" + std::to_string(counter_++))) {
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() { std::filesystem::remove_all(path_); }
  const std::filesystem::path& path() const { return path_; }

 private:
  static inline int counter_ = 0;
  std::filesystem::path path_;
};

}  // namespace unthrottle::deploy::testing
