#pragma once
// The wire_peer helper run as a child process, talking to the test through its stdout.

#include <string>
#include <vector>

#include "common/child_process.h"

namespace unthrottle::wire::testing {

class PeerProcess : public ChildProcess {
 public:
  // Starts wire_peer (built beside the tests) with `args`. Throws std::runtime_error.
  explicit PeerProcess(const std::vector<std::string>& args) : ChildProcess(Argv(args)) {}

 private:
  static std::vector<std::string> Argv(const std::vector<std::string>& args) {
    std::vector<std::string> argv{WIRE_PEER_PATH};
    argv.insert(argv.end(), args.begin(), args.end());
    return argv;
  }
};

}  // namespace unthrottle::wire::testing
