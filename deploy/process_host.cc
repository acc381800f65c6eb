// Process mode: one child process per role, started from the role executables beside the
// launcher with the run folder's resolved config. A crashed actor is restarted (it resumes
// from the replay's credit); any other role's crash ends the run with a pointer to its log.

#include <fcntl.h>
#include <sched.h>
#include <signal.h>
#include <spdlog/spdlog.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <thread>

#include "deploy/role_host.h"

namespace unthrottle::deploy {
namespace {

struct Child {
  std::string name;        // "replay", "actor/1"
  std::string executable;  // "unthrottle-actor"
  std::vector<std::string> extra_args;
  int core = -1;  // pinned core, or -1
  pid_t pid = -1;
  bool is_actor = false;
};

std::string LogName(const std::string& role) {
  std::string name = role;
  for (char& c : name)
    if (c == '/') c = '-';
  return name + ".log";
}

class ProcessHost : public RoleHost {
 public:
  explicit ProcessHost(const HostSetup& setup) : setup_(setup) {}
  ~ProcessHost() override { Stop(/*grace_s=*/0); }

  void Start() override {
    const int cores = static_cast<int>(std::max(1L, sysconf(_SC_NPROCESSORS_ONLN)));
    int next_core = 0;
    auto add = [&](std::string name, std::string executable, std::vector<std::string> args,
                   bool is_actor) {
      Child child{std::move(name), std::move(executable), std::move(args),
                  setup_.config.actor().pin_cores() ? next_core++ % cores : -1};
      child.is_actor = is_actor;
      children_.push_back(std::move(child));
    };
    add("replay", "unthrottle-replay", {}, false);
    add("learner", "unthrottle-learner", {}, false);
    add("evaluator", "unthrottle-evaluator", {}, false);
    for (int actor = 0; actor < setup_.config.actor().num_actors(); ++actor)
      add("actor/" + std::to_string(actor), "unthrottle-actor",
          {"--actor-id", std::to_string(actor)}, true);
    for (Child& child : children_) Spawn(child);
  }

  void Check() override {
    for (Child& child : children_) {
      if (child.pid <= 0) continue;
      int status = 0;
      const pid_t done = waitpid(child.pid, &status, WNOHANG);
      if (done != child.pid) continue;
      child.pid = -1;
      const bool clean = WIFEXITED(status) && WEXITSTATUS(status) == 0;
      // The learner and the evaluator end by themselves after the final evaluation.
      if (clean && !child.is_actor && child.name != "replay") continue;
      const std::string how = WIFSIGNALED(status)
                                  ? "was killed by signal " + std::to_string(WTERMSIG(status))
                                  : "exited with status " + std::to_string(WEXITSTATUS(status));
      const std::string log = (setup_.run_dir / "logs" / LogName(child.name)).string();
      if (child.is_actor && restarts_ < setup_.max_actor_restarts) {
        ++restarts_;
        spdlog::warn("launcher: {} {}; restarting it (restart {} of at most {}), log {}",
                     child.name, how, restarts_, setup_.max_actor_restarts, log);
        Spawn(child);
        continue;
      }
      throw std::runtime_error(child.name + " " + how + "; see " + log);
    }
  }

  void Stop(double grace_s) override {
    const auto deadline =
        std::chrono::steady_clock::now() + std::chrono::duration<double>(grace_s);
    auto reap = [&] {
      bool running = false;
      for (Child& child : children_) {
        if (child.pid <= 0) continue;
        int status = 0;
        if (waitpid(child.pid, &status, WNOHANG) == child.pid)
          child.pid = -1;
        else
          running = true;
      }
      return running;
    };
    while (reap() && std::chrono::steady_clock::now() < deadline)
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    // SIGTERM lets the replay snapshot and the learner checkpoint on the way out.
    for (Child& child : children_)
      if (child.pid > 0) kill(child.pid, SIGTERM);
    const auto term_deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
    while (reap() && std::chrono::steady_clock::now() < term_deadline)
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    for (Child& child : children_) {
      if (child.pid <= 0) continue;
      spdlog::warn("launcher: {} did not stop; killing it", child.name);
      kill(child.pid, SIGKILL);
      waitpid(child.pid, nullptr, 0);
      child.pid = -1;
    }
  }

  int actor_restarts() const override { return restarts_; }

 private:
  void Spawn(Child& child) {
    const std::string executable = (setup_.bin_dir / child.executable).string();
    if (access(executable.c_str(), X_OK) != 0)
      throw std::runtime_error(executable + ": role executable not found (build it first)");
    std::vector<std::string> args{executable, "--config",
                                  (setup_.run_dir / "config.txtpb").string(), "--run-dir",
                                  setup_.run_dir.string()};
    args.insert(args.end(), child.extra_args.begin(), child.extra_args.end());
    const std::string log = (setup_.run_dir / "logs" / LogName(child.name)).string();
    const pid_t pid = fork();
    if (pid < 0) throw std::runtime_error("fork failed for " + child.name);
    if (pid == 0) {
      const int fd = open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
      if (fd >= 0) {
        dup2(fd, STDOUT_FILENO);
        dup2(fd, STDERR_FILENO);
        close(fd);
      }
      if (child.core >= 0) {
        cpu_set_t set;
        CPU_ZERO(&set);
        CPU_SET(child.core, &set);
        sched_setaffinity(0, sizeof(set), &set);
      }
      std::vector<char*> argv;
      for (auto& arg : args) argv.push_back(arg.data());
      argv.push_back(nullptr);
      execv(argv[0], argv.data());
      _exit(127);
    }
    child.pid = pid;
    spdlog::debug("launcher: started {} (pid {})", child.name, pid);
  }

  HostSetup setup_;
  std::vector<Child> children_;
  int restarts_ = 0;
};

}  // namespace

std::unique_ptr<RoleHost> MakeProcessHost(const HostSetup& setup) {
  return std::make_unique<ProcessHost>(setup);
}

}  // namespace unthrottle::deploy
