#pragma once
// A child process that answers protobuf requests (proto/unthrottle/bridge.proto's framing:
// a 4-byte little-endian length, then the message) on a socket, one answer per request. It
// knows nothing of environments: PythonEnv runs the bridge's Python server in one.
//
// The child gets one end of a socket pair on file descriptor kChildFd, /dev/null as stdin,
// and a pipe as stdout and stderr, read by this process while it waits for an answer: each
// complete line is logged (spdlog debug, prefixed with the process's name) and the last
// kTailBytes are kept for error messages. The child runs in a process group of its own, so a
// Ctrl-C in the terminal reaches only the parent, which ends the child itself.

#include <google/protobuf/message_lite.h>
#include <sys/types.h>

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace unthrottle::actors {

// A child that could not be started, exited, timed out or sent garbage. what() says which
// and includes the child's last output.
class BridgeProcessError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class BridgeProcess {
 public:
  static constexpr int kChildFd = 3;
  static constexpr size_t kTailBytes = 4096;
  static constexpr uint32_t kMaxFrameBytes = 64u << 20;

  // Starts argv[0] (searched on PATH when it has no slash) with argv[1..]. `name` prefixes
  // its logged output. Throws BridgeProcessError when it cannot be started.
  BridgeProcess(std::string name, const std::vector<std::string>& argv);
  // Stop(/*grace_s=*/2).
  ~BridgeProcess();
  BridgeProcess(const BridgeProcess&) = delete;
  BridgeProcess& operator=(const BridgeProcess&) = delete;

  // Sends `request` and reads one answer into `response`, the whole exchange within
  // timeout_s seconds; `what` names the request in errors ("step"). Throws BridgeProcessError when
  // the child has exited (with its exit status), did not answer in time (it is then killed and
  // reaped), sent a frame over kMaxFrameBytes or one that does not parse; after a throw the child
  // is stopped.
  void Call(const google::protobuf::MessageLite& request, google::protobuf::MessageLite& response,
            double timeout_s, const std::string& what);

  // Closes this end of the socket (the child reads end of file), waits up to grace_s for it
  // to exit, then kills its process group; reaps it. Safe to call again.
  void Stop(double grace_s);

  pid_t pid() const { return pid_; }
  // False once the child has been reaped.
  bool running() const { return !reaped_; }
  // The child's last output (up to kTailBytes, from a line start), trailing newline removed.
  std::string OutputTail() const;
  // How the child ended: "exited with status 3", "was killed by signal 9"; empty while it runs.
  const std::string& exit_description() const { return exit_description_; }

 private:
  // Reads what the output pipe holds now, or waits up to timeout_ms for some.
  void DrainOutput(int timeout_ms);
  void AppendOutput(const char* data, size_t size);
  // Reaps the child if it has exited (with `block`, waits until it has); returns whether it
  // is reaped.
  bool Reap(bool block);
  // Stops the child and throws BridgeProcessError(problem + how it ended + its output).
  [[noreturn]] void Fail(const std::string& problem);

  std::string name_;
  pid_t pid_ = -1;
  bool reaped_ = true;
  int socket_ = -1;  // this end of the socket pair
  int output_ = -1;  // read end of the child's stdout/stderr pipe
  std::string tail_;
  std::string partial_line_;  // output after the last newline, not yet logged
  std::string exit_description_;
};

}  // namespace unthrottle::actors
