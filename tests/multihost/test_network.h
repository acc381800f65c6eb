#pragma once
// Two "hosts" on this machine for the multi-host tests: network namespaces joined by a veth
// pair, each end with an address in a private test subnet (10.231.N.0/24) that exists only
// inside the two namespaces, so the tests' traffic never reaches another machine or this
// one's own interfaces. Needs root and `ip netns` (iproute2).

#include <sys/types.h>

#include <chrono>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "common/child_process.h"

namespace unthrottle::multihost {

struct Host {
  std::string netns;      // the namespace's name, for `ip netns exec`
  std::string address;    // its end of the veth pair, e.g. "10.231.7.1"
  std::string interface;  // that end's name inside the namespace
};

class TestNetwork {
 public:
  // Why the namespaces cannot be made here (not root, `ip netns` missing or refused), or
  // nullopt when they can.
  static std::optional<std::string> Unavailable();

  // Creates both namespaces, the veth pair between them and their addresses, with loopback
  // up in each. Namespaces left behind by test processes that died are deleted first. Throws
  // std::runtime_error naming the command that failed (after deleting what it made).
  TestNetwork();
  // Deletes both namespaces (the veth pair goes with them). Processes still running inside
  // must have been ended first.
  ~TestNetwork();
  TestNetwork(const TestNetwork&) = delete;
  TestNetwork& operator=(const TestNetwork&) = delete;

  const Host& a() const { return a_; }
  const Host& b() const { return b_; }

 private:
  void Delete();

  Host a_;
  Host b_;
};

// A program run inside a namespace (`ip netns exec NS ...`): its stdout read line by line
// through a pipe, its stderr appended to a log file. `ip netns exec` enters the namespace and
// execs the program, so the child's pid is the program's.
class NamespaceProcess : public ChildProcess {
 public:
  // Starts `argv` in `netns` with this process's environment. Throws std::runtime_error.
  NamespaceProcess(const std::string& netns, const std::vector<std::string>& argv,
                   const std::filesystem::path& log)
      : ChildProcess(Argv(netns, argv), {}, log), log_(log) {}
  const std::filesystem::path& log() const { return log_; }

 private:
  static std::vector<std::string> Argv(const std::string& netns,
                                       const std::vector<std::string>& argv) {
    std::vector<std::string> full{"ip", "netns", "exec", netns};
    full.insert(full.end(), argv.begin(), argv.end());
    return full;
  }

  std::filesystem::path log_;
};

// Runs a shell command; returns its exit status.
int Shell(const std::string& command);

}  // namespace unthrottle::multihost
