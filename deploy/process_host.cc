// Process mode: one child process per role, started from the role executables beside the
// launcher with the run folder's resolved config. Restarted roles get --restore.
//
// Each child runs in its own process group, so a Ctrl-C at the terminal reaches only the
// launcher, which then suspends the run at a consistent cut; and each gets SIGTERM when the
// launcher's thread dies (PR_SET_PDEATHSIG), which makes the roles cut and save their state
// rather than run on orphaned.

#include <fcntl.h>
#include <sched.h>
#include <signal.h>
#include <spdlog/spdlog.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <stdexcept>
#include <thread>

#include "common/role_name.h"
#include "common/run_config.h"
#include "deploy/role_host.h"

namespace unthrottle::deploy {
namespace {

struct Child {
  std::string name;        // "replay", "actor/1"
  std::string executable;  // "unthrottle-actor"
  std::vector<std::string> extra_args;
  int core = -1;  // pinned core, or -1
  pid_t pid = -1;
};

std::string LogName(const std::string& role) {
  std::string name = role;
  for (char& c : name)
    if (c == '/') c = '-';
  return name + ".log";
}

std::string How(int status) {
  if (WIFSIGNALED(status)) return "was killed by signal " + std::to_string(WTERMSIG(status));
  return "exited with status " + std::to_string(WEXITSTATUS(status));
}

class ProcessHost : public RoleHost {
 public:
  explicit ProcessHost(const HostSetup& setup) : setup_(setup) {}
  ~ProcessHost() override { Stop(/*grace_s=*/0); }

  void Start() override {
    const int cores = MachineCores();
    int next_core = 0;
    auto add = [&](std::string name, std::string executable, std::vector<std::string> args) {
      children_.push_back(Child{std::move(name), std::move(executable), std::move(args),
                                setup_.config.actor().pin_cores() ? next_core++ % cores : -1});
    };
    for (const RoleName& role : RunRoles(setup_.config.actor().num_actors())) {
      std::vector<std::string> args;
      if (role.is_actor()) args = {"--actor-id", std::to_string(role.actor_id())};
      add(role.str(), std::string("unthrottle-") + RoleKindName(role.kind()), std::move(args));
    }
    for (Child& child : children_) Spawn(child, setup_.restore);
  }

  std::vector<RoleExit> Reap() override {
    std::vector<RoleExit> exits;
    for (Child& child : children_) {
      if (child.pid <= 0) continue;
      int status = 0;
      if (waitpid(child.pid, &status, WNOHANG) != child.pid) continue;
      child.pid = -1;
      exits.push_back(RoleExit{child.name, WIFEXITED(status) && WEXITSTATUS(status) == 0,
                               How(status), LogPath(child)});
    }
    return exits;
  }

  bool CanRestart() const override { return true; }

  void Restart(const std::string& role) override {
    Child& child = Find(role);
    if (child.pid > 0) throw std::logic_error("launcher: " + role + " is still running");
    Spawn(child, /*restore=*/true);
  }

  void Kill(const std::string& role) override {
    const Child& child = Find(role);
    if (child.pid > 0) kill(child.pid, SIGKILL);
  }

  int Running() const override {
    int running = 0;
    for (const Child& child : children_) running += child.pid > 0 ? 1 : 0;
    return running;
  }

  bool IsRunning(const std::string& role) const override {
    for (const Child& child : children_)
      if (child.name == role) return child.pid > 0;
    return false;
  }

  void Stop(double grace_s) override {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(grace_s);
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
    // SIGTERM lets the replay snapshot, the learner cut and the actors save on the way out.
    for (Child& child : children_)
      if (child.pid > 0) kill(child.pid, SIGTERM);
    const auto term_deadline = std::chrono::steady_clock::now() + std::chrono::seconds(15);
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

 private:
  Child& Find(const std::string& role) {
    for (Child& child : children_)
      if (child.name == role) return child;
    throw std::logic_error("launcher: no role " + role);
  }

  std::filesystem::path LogPath(const Child& child) const {
    return setup_.run_dir / "logs" / LogName(child.name);
  }

  void Spawn(Child& child, bool restore) {
    const std::string executable = (setup_.bin_dir / child.executable).string();
    if (access(executable.c_str(), X_OK) != 0)
      throw std::runtime_error(executable + ": role executable not found (build it first)");
    std::vector<std::string> args{executable, "--config",
                                  (setup_.run_dir / "config.txtpb").string(), "--run-dir",
                                  setup_.run_dir.string()};
    args.insert(args.end(), child.extra_args.begin(), child.extra_args.end());
    if (restore) args.push_back("--restore");
    const std::string log = LogPath(child).string();
    const pid_t parent = getpid();
    const pid_t pid = fork();
    if (pid < 0) throw std::runtime_error("fork failed for " + child.name);
    if (pid == 0) {
      setpgid(0, 0);
      prctl(PR_SET_PDEATHSIG, SIGTERM);
      if (getppid() != parent) _exit(1);  // the launcher died before prctl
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
    spdlog::debug("launcher: started {} (pid {}){}", child.name, pid, restore ? " restoring" : "");
  }

  HostSetup setup_;
  std::vector<Child> children_;
};

}  // namespace

std::unique_ptr<RoleHost> MakeProcessHost(const HostSetup& setup) {
  return std::make_unique<ProcessHost>(setup);
}

}  // namespace unthrottle::deploy
