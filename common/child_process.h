#pragma once
// A child process whose standard output the parent reads through a pipe: a test's peer, a
// program inside a network namespace, a benchmark's receiver or ddsperf. The child is killed
// when the object goes, so a failing test or benchmark leaves nothing running.

#include <sys/types.h>

#include <chrono>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace unthrottle {

class ChildProcess {
 public:
  // Runs `argv` (argv[0] a path, or a name looked up on PATH) with this process's
  // environment plus `extra_env` ("NAME=value"); its stderr is appended to `stderr_log`
  // when given, else shared with this process. Throws std::runtime_error naming the program.
  explicit ChildProcess(const std::vector<std::string>& argv,
                        const std::vector<std::string>& extra_env = {},
                        const std::optional<std::filesystem::path>& stderr_log = std::nullopt);
  // Kills the child if it still runs.
  virtual ~ChildProcess();
  // Its process id (for /proc/<pid>/); -1 once it was reaped.
  pid_t pid() const { return pid_; }
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  // The next line of its output without the newline, waiting at most `timeout`; nullopt on
  // timeout or once it closed its output.
  std::optional<std::string> ReadLine(std::chrono::milliseconds timeout);
  // Its exit status (128 + the signal when a signal ended it) once it ended by itself,
  // waiting at most `timeout`; nullopt on timeout. The same status on every later call.
  std::optional<int> Wait(std::chrono::milliseconds timeout);
  // Ends it unless it ended already: SIGTERM, then SIGKILL after `grace`. Its exit status.
  int Stop(std::chrono::milliseconds grace);

  struct Outcome {
    std::string output;         // what it wrote and ReadLine had not taken
    std::optional<int> status;  // its exit status; nullopt if it had to be killed
    double cpu_seconds = 0;     // user + system time of the whole process
  };
  // Reads its output until it closes it and waits for it to exit, at most `timeout` in all;
  // kills it then.
  Outcome Finish(std::chrono::milliseconds timeout);

 private:
  // Reaps the child if it exited (or, with `block`, once it does).
  bool Reap(bool block);

  pid_t pid_ = -1;
  int output_ = -1;
  std::string buffered_;
  std::optional<int> status_;  // once reaped
  double cpu_seconds_ = 0;
};

}  // namespace unthrottle
