#include "tests/multihost/test_network.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <sstream>
#include <stdexcept>
#include <thread>

extern char** environ;

namespace unthrottle::multihost {
namespace {

constexpr char kPrefix[] = "unthrottle-test-";

std::string Output(const std::string& command) {
  std::string text;
  if (FILE* pipe = popen(command.c_str(), "r")) {
    char chunk[4096];
    size_t got;
    while ((got = std::fread(chunk, 1, sizeof(chunk), pipe)) > 0) text.append(chunk, got);
    pclose(pipe);
  }
  return text;
}

void Run(const std::string& command) {
  if (Shell(command + " 2>/dev/null") != 0) throw std::runtime_error("failed: " + command);
}

// Namespaces of ours whose test process is gone (killed before its destructor ran).
void DeleteStale() {
  std::istringstream lines(Output("ip netns list 2>/dev/null"));
  for (std::string line; std::getline(lines, line);) {
    const std::string name = line.substr(0, line.find(' '));
    if (name.rfind(kPrefix, 0) != 0) continue;
    const long pid = std::atol(name.c_str() + std::strlen(kPrefix));
    if (pid > 0 && kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH)
      Shell("ip netns del " + name + " 2>/dev/null");
  }
}

}  // namespace

int Shell(const std::string& command) {
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128;
}

std::optional<std::string> TestNetwork::Unavailable() {
  if (geteuid() != 0) return std::string("needs root to create network namespaces");
  if (Shell("ip -V >/dev/null 2>&1") != 0) return std::string("`ip` (iproute2) is not installed");
  const std::string probe = std::string(kPrefix) + std::to_string(getpid()) + "-probe";
  if (Shell("ip netns add " + probe + " 2>/dev/null") != 0)
    return std::string("`ip netns add` is refused here (no CAP_SYS_ADMIN?)");
  Shell("ip netns del " + probe + " 2>/dev/null");
  return std::nullopt;
}

TestNetwork::TestNetwork() {
  static std::atomic<int> counter{0};
  const int n = counter++;
  DeleteStale();
  const std::string name =
      std::string(kPrefix) + std::to_string(getpid()) + "-" + std::to_string(n);
  const std::string subnet = "10.231." + std::to_string((getpid() + n) % 250) + ".";
  a_ = Host{name + "-a", subnet + "1", "ut0"};
  b_ = Host{name + "-b", subnet + "2", "ut0"};
  try {
    Run("ip netns add " + a_.netns);
    Run("ip netns add " + b_.netns);
    // Made inside the namespaces: the pair never exists among this machine's interfaces.
    Run("ip -n " + a_.netns + " link add " + a_.interface + " type veth peer name " + b_.interface +
        " netns " + b_.netns);
    for (const Host* host : {&a_, &b_}) {
      Run("ip -n " + host->netns + " addr add " + host->address + "/24 dev " + host->interface);
      Run("ip -n " + host->netns + " link set " + host->interface + " up");
      Run("ip -n " + host->netns + " link set lo up");
    }
  } catch (...) {
    Delete();
    throw;
  }
}

TestNetwork::~TestNetwork() { Delete(); }

void TestNetwork::Delete() {
  for (const Host* host : {&a_, &b_})
    if (!host->netns.empty()) Shell("ip netns del " + host->netns + " 2>/dev/null");
}

NamespaceProcess::NamespaceProcess(const std::string& netns, const std::vector<std::string>& argv,
                                   const std::filesystem::path& log)
    : log_(log) {
  int pipe_fds[2];
  if (pipe(pipe_fds) != 0) throw std::runtime_error(std::string("pipe: ") + strerror(errno));
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, pipe_fds[1], STDOUT_FILENO);
  posix_spawn_file_actions_addclose(&actions, pipe_fds[0]);
  posix_spawn_file_actions_addclose(&actions, pipe_fds[1]);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, log.c_str(),
                                   O_WRONLY | O_CREAT | O_APPEND, 0644);
  // `ip netns exec` enters the namespace and execs the program: the pid stays the program's.
  std::vector<std::string> strings{"ip", "netns", "exec", netns};
  strings.insert(strings.end(), argv.begin(), argv.end());
  std::vector<char*> args;
  for (std::string& arg : strings) args.push_back(arg.data());
  args.push_back(nullptr);
  const int spawned = posix_spawnp(&pid_, "ip", &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  close(pipe_fds[1]);
  if (spawned != 0) {
    close(pipe_fds[0]);
    throw std::runtime_error("cannot start ip netns exec " + netns + ": " + strerror(spawned));
  }
  output_ = pipe_fds[0];
}

NamespaceProcess::~NamespaceProcess() {
  if (pid_ > 0) {
    kill(pid_, SIGKILL);
    waitpid(pid_, nullptr, 0);
  }
  if (output_ >= 0) close(output_);
}

std::optional<std::string> NamespaceProcess::ReadLine(std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    const size_t newline = buffered_.find('\n');
    if (newline != std::string::npos) {
      std::string line = buffered_.substr(0, newline);
      buffered_.erase(0, newline + 1);
      return line;
    }
    const auto remaining = std::chrono::duration_cast<std::chrono::milliseconds>(
        deadline - std::chrono::steady_clock::now());
    if (remaining.count() <= 0) return std::nullopt;
    pollfd descriptor{output_, POLLIN, 0};
    if (poll(&descriptor, 1, static_cast<int>(remaining.count())) <= 0) continue;
    char chunk[4096];
    const ssize_t got = read(output_, chunk, sizeof(chunk));
    if (got <= 0) return std::nullopt;
    buffered_.append(chunk, static_cast<size_t>(got));
  }
}

std::optional<int> NamespaceProcess::Wait(std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    if (pid_ <= 0) return status_;
    int status = 0;
    if (waitpid(pid_, &status, WNOHANG) == pid_) {
      pid_ = -1;
      status_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      return status_;
    }
    if (std::chrono::steady_clock::now() >= deadline) return std::nullopt;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

int NamespaceProcess::Stop(std::chrono::milliseconds grace) {
  if (pid_ > 0) kill(pid_, SIGTERM);
  if (const std::optional<int> status = Wait(grace)) return *status;
  kill(pid_, SIGKILL);
  waitpid(pid_, nullptr, 0);
  pid_ = -1;
  status_ = 128 + SIGKILL;
  return *status_;
}

}  // namespace unthrottle::multihost
