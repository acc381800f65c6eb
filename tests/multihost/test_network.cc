#include "tests/multihost/test_network.h"

#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <sstream>
#include <stdexcept>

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

}  // namespace unthrottle::multihost
