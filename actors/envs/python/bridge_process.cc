#include "actors/envs/python/bridge_process.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <spdlog/spdlog.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <utility>

extern char** environ;

namespace unthrottle::actors {
namespace {

using Clock = std::chrono::steady_clock;

std::string ErrnoText(const std::string& what, int error) {
  return what + ": " + std::strerror(error);
}

// A descriptor closed when it goes out of scope unless released.
class OwnedFd {
 public:
  explicit OwnedFd(int fd) : fd_(fd) {}
  ~OwnedFd() {
    if (fd_ >= 0) close(fd_);
  }
  OwnedFd(const OwnedFd&) = delete;
  OwnedFd& operator=(const OwnedFd&) = delete;
  int get() const { return fd_; }
  int release() { return std::exchange(fd_, -1); }
  // Closes the descriptor held and holds `fd` instead.
  void reset(int fd) {
    if (fd_ >= 0) close(fd_);
    fd_ = fd;
  }

 private:
  int fd_;
};

// Moves fd above the standard descriptors and kChildFd, close-on-exec, so that the child's
// dup2 onto them always makes a fresh descriptor (dup2 of a descriptor onto itself would
// keep close-on-exec).
void Relocate(OwnedFd& fd) {
  if (fd.get() > BridgeProcess::kChildFd) return;
  const int moved = fcntl(fd.get(), F_DUPFD_CLOEXEC, BridgeProcess::kChildFd + 1);
  if (moved < 0) throw BridgeProcessError(ErrnoText("fcntl(F_DUPFD_CLOEXEC)", errno));
  fd.reset(moved);
}

std::string DescribeStatus(int status) {
  if (WIFEXITED(status)) return "exited with status " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status)) {
    const int signal = WTERMSIG(status);
    return "was killed by signal " + std::to_string(signal) + " (" + strsignal(signal) + ")";
  }
  return "ended with wait status " + std::to_string(status);
}

// The spawn's descriptor plan and attributes, released on every path.
struct SpawnPlan {
  posix_spawn_file_actions_t actions;
  posix_spawnattr_t attributes;
  SpawnPlan() {
    posix_spawn_file_actions_init(&actions);
    posix_spawnattr_init(&attributes);
  }
  ~SpawnPlan() {
    posix_spawn_file_actions_destroy(&actions);
    posix_spawnattr_destroy(&attributes);
  }
};

}  // namespace

BridgeProcess::BridgeProcess(std::string name, const std::vector<std::string>& argv)
    : name_(std::move(name)) {
  if (argv.empty()) throw BridgeProcessError(name_ + ": no program to start");
  int sockets[2];
  if (socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, sockets) != 0) {
    throw BridgeProcessError(name_ + ": " + ErrnoText("socketpair", errno));
  }
  OwnedFd parent_socket(sockets[0]), child_socket(sockets[1]);
  int pipe_fds[2];
  if (pipe2(pipe_fds, O_CLOEXEC) != 0) {
    throw BridgeProcessError(name_ + ": " + ErrnoText("pipe2", errno));
  }
  OwnedFd parent_output(pipe_fds[0]), child_output(pipe_fds[1]);
  Relocate(child_socket);
  Relocate(child_output);

  SpawnPlan plan;
  posix_spawn_file_actions_addopen(&plan.actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_adddup2(&plan.actions, child_output.get(), STDOUT_FILENO);
  posix_spawn_file_actions_adddup2(&plan.actions, child_output.get(), STDERR_FILENO);
  posix_spawn_file_actions_adddup2(&plan.actions, child_socket.get(), kChildFd);
  // Its own process group (out of reach of the terminal's Ctrl-C), no blocked signals and
  // default dispositions for those a parent commonly handles or ignores.
  sigset_t none, defaults;
  sigemptyset(&none);
  sigemptyset(&defaults);
  for (int signal : {SIGPIPE, SIGINT, SIGTERM, SIGHUP, SIGQUIT, SIGCHLD})
    sigaddset(&defaults, signal);
  posix_spawnattr_setflags(&plan.attributes,
                           POSIX_SPAWN_SETPGROUP | POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF);
  posix_spawnattr_setpgroup(&plan.attributes, 0);
  posix_spawnattr_setsigmask(&plan.attributes, &none);
  posix_spawnattr_setsigdefault(&plan.attributes, &defaults);

  std::vector<char*> args;
  for (const std::string& arg : argv) args.push_back(const_cast<char*>(arg.c_str()));
  args.push_back(nullptr);
  const int error =
      posix_spawnp(&pid_, argv[0].c_str(), &plan.actions, &plan.attributes, args.data(), environ);
  if (error != 0) {
    throw BridgeProcessError(name_ + ": cannot start " + ErrnoText("'" + argv[0] + "'", error));
  }
  reaped_ = false;
  socket_ = parent_socket.release();
  output_ = parent_output.release();
  fcntl(output_, F_SETFL, fcntl(output_, F_GETFL) | O_NONBLOCK);
}

BridgeProcess::~BridgeProcess() { Stop(/*grace_s=*/2); }

void BridgeProcess::AppendOutput(const char* data, size_t size) {
  tail_.append(data, size);
  if (tail_.size() > 2 * kTailBytes) tail_.erase(0, tail_.size() - kTailBytes);
  partial_line_.append(data, size);
  for (size_t end = partial_line_.find('\n'); end != std::string::npos;
       end = partial_line_.find('\n')) {
    spdlog::debug("{}: {}", name_, partial_line_.substr(0, end));
    partial_line_.erase(0, end + 1);
  }
}

void BridgeProcess::DrainOutput(int timeout_ms) {
  if (output_ < 0) return;
  pollfd ready{output_, POLLIN, 0};
  if (poll(&ready, 1, timeout_ms) <= 0) return;
  char buffer[4096];
  for (;;) {
    const ssize_t n = read(output_, buffer, sizeof(buffer));
    if (n > 0) {
      AppendOutput(buffer, static_cast<size_t>(n));
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n == 0) {  // every writer is gone
      if (!partial_line_.empty()) spdlog::debug("{}: {}", name_, partial_line_);
      partial_line_.clear();
      close(output_);
      output_ = -1;
    }
    return;
  }
}

std::string BridgeProcess::OutputTail() const {
  std::string tail = tail_;
  if (tail.size() > kTailBytes) {
    tail.erase(0, tail.size() - kTailBytes);
    const size_t line_start = tail.find('\n');
    if (line_start != std::string::npos) tail.erase(0, line_start + 1);
  }
  while (!tail.empty() && tail.back() == '\n') tail.pop_back();
  return tail;
}

bool BridgeProcess::Reap(bool block) {
  if (reaped_) return true;
  int status = 0;
  pid_t done;
  do {
    done = waitpid(pid_, &status, block ? 0 : WNOHANG);
  } while (done < 0 && errno == EINTR);
  if (done == pid_) {
    exit_description_ = DescribeStatus(status);
  } else if (done < 0) {  // not our child any more (ECHILD): nothing left to reap
    exit_description_ = "could not be waited for (" + std::string(std::strerror(errno)) + ")";
  } else {
    return false;
  }
  reaped_ = true;
  return true;
}

void BridgeProcess::Stop(double grace_s) {
  if (socket_ >= 0) {
    close(socket_);
    socket_ = -1;
  }
  if (!reaped_) {
    const Clock::time_point deadline =
        Clock::now() + std::chrono::duration_cast<Clock::duration>(
                           std::chrono::duration<double>(std::max(0.0, grace_s)));
    // Reading the output meanwhile keeps a child that prints on its way out from blocking.
    while (!Reap(/*block=*/false) && Clock::now() < deadline) DrainOutput(/*timeout_ms=*/5);
    if (!reaped_) {
      kill(-pid_, SIGKILL);
      kill(pid_, SIGKILL);
      Reap(/*block=*/true);
    }
  }
  // The group is gone, so the pipe ends soon; a grandchild that escaped it cannot hold
  // this up for long.
  for (int i = 0; i < 20 && output_ >= 0; ++i) DrainOutput(/*timeout_ms=*/10);
  if (output_ >= 0) {
    close(output_);
    output_ = -1;
  }
}

void BridgeProcess::Fail(const std::string& problem) {
  Stop(/*grace_s=*/1);
  std::string message = name_ + " (pid " + std::to_string(pid_) + ") " + problem;
  if (!exit_description_.empty()) message += "; the process " + exit_description_;
  const std::string tail = OutputTail();
  message +=
      tail.empty() ? " (it wrote nothing on stdout/stderr)" : "\n--- its last output ---\n" + tail;
  throw BridgeProcessError(message);
}

void BridgeProcess::Call(const google::protobuf::MessageLite& request,
                         google::protobuf::MessageLite& response, double timeout_s,
                         const std::string& what) {
  if (reaped_) Fail("cannot answer " + what + ": it is not running");
  DrainOutput(/*timeout_ms=*/0);
  const Clock::time_point deadline =
      Clock::now() + std::chrono::duration_cast<Clock::duration>(
                         std::chrono::duration<double>(std::max(0.0, timeout_s)));

  std::string frame(4, '\0');
  const uint32_t size = static_cast<uint32_t>(request.ByteSizeLong());
  for (int i = 0; i < 4; ++i) frame[i] = static_cast<char>((size >> (8 * i)) & 0xff);
  request.AppendToString(&frame);
  for (size_t sent = 0; sent < frame.size();) {
    const ssize_t n = send(socket_, frame.data() + sent, frame.size() - sent, MSG_NOSIGNAL);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) Fail("could not be sent " + what + " (" + std::string(std::strerror(errno)) + ")");
    sent += static_cast<size_t>(n);
  }

  // The answer: 4 bytes of length, then the message, read as it comes while the output
  // pipe is drained.
  std::string received;
  size_t wanted = 4;
  bool have_header = false;
  while (received.size() < wanted) {
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
    if (left.count() <= 0) {
      char seconds[32];
      std::snprintf(seconds, sizeof(seconds), "%g", timeout_s);
      Fail("did not answer " + what + " within " + seconds + " s (it was killed)");
    }
    pollfd ready[2] = {{socket_, POLLIN, 0}, {output_, POLLIN, 0}};
    const int wait_ms = static_cast<int>(std::min<int64_t>(left.count(), 1000));
    const int count = poll(ready, output_ >= 0 ? 2 : 1, wait_ms);
    if (count < 0 && errno != EINTR) Fail(ErrnoText("could not be polled", errno));
    if (count <= 0) continue;
    if (output_ >= 0 && ready[1].revents != 0) DrainOutput(/*timeout_ms=*/0);
    if (ready[0].revents == 0) continue;
    char buffer[65536];
    const size_t room = std::min(sizeof(buffer), wanted - received.size());
    const ssize_t n = recv(socket_, buffer, room, MSG_DONTWAIT);
    if (n < 0 && (errno == EINTR || errno == EAGAIN)) continue;
    if (n < 0) Fail(ErrnoText("could not be read from", errno));
    if (n == 0) Fail("closed the connection before answering " + what);
    received.append(buffer, static_cast<size_t>(n));
    if (!have_header && received.size() == 4) {
      uint32_t length = 0;
      for (int i = 0; i < 4; ++i) {
        length |= static_cast<uint32_t>(static_cast<uint8_t>(received[i])) << (8 * i);
      }
      if (length > kMaxFrameBytes) {
        Fail("answered " + what + " with a frame of " + std::to_string(length) +
             " bytes, over the limit of " + std::to_string(kMaxFrameBytes));
      }
      have_header = true;
      wanted = 4 + length;
    }
  }
  if (!response.ParseFromArray(received.data() + 4, static_cast<int>(received.size() - 4))) {
    Fail("answered " + what + " with bytes that do not parse as " + response.GetTypeName());
  }
}

}  // namespace unthrottle::actors
