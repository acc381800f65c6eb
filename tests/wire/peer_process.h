#pragma once
// The wire_peer helper run as a child process, talking to the test through its stdout.

#include <sys/types.h>

#include <chrono>
#include <optional>
#include <string>
#include <vector>

namespace unthrottle::wire::testing {

class PeerProcess {
 public:
  // Starts wire_peer (built beside the tests) with `args`. Throws std::runtime_error.
  explicit PeerProcess(const std::vector<std::string>& args);
  // Kills the child if it still runs.
  ~PeerProcess();
  PeerProcess(const PeerProcess&) = delete;
  PeerProcess& operator=(const PeerProcess&) = delete;

  // The child's next line of output (without the newline), waiting at most `timeout`;
  // nullopt on timeout or when the child closed its output.
  std::optional<std::string> ReadLine(std::chrono::milliseconds timeout);
  // The child's exit status after it ends by itself, waiting at most `timeout`; nullopt on
  // timeout (the destructor kills it).
  std::optional<int> Wait(std::chrono::milliseconds timeout);

 private:
  pid_t pid_ = -1;
  int output_ = -1;
  std::string buffered_;
};

}  // namespace unthrottle::wire::testing
