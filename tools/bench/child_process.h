#pragma once
// A child process whose output the benchmark reads: itself as the receiver, or ddsperf.

#include <sys/types.h>

#include <chrono>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace unthrottle::bench {

class ChildProcess {
 public:
  // Runs `argv` (argv[0] a path) with the current environment plus `extra_env`
  // ("NAME=value"), its stdout read through a pipe. Throws std::runtime_error.
  ChildProcess(const std::vector<std::string>& argv, const std::vector<std::string>& extra_env);
  // Kills the child if it still runs.
  ~ChildProcess();
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  struct Outcome {
    std::string output;         // everything it wrote on stdout
    std::optional<int> status;  // its exit status; nullopt if it had to be killed
    double cpu_seconds = 0;     // user + system time of the whole process
  };
  // Waits for the child to exit, at most `timeout`; kills it then.
  Outcome Finish(std::chrono::milliseconds timeout);

 private:
  pid_t pid_ = -1;
  int output_ = -1;
};

}  // namespace unthrottle::bench
