#pragma once
// The `unthrottle` executable beside the test binary, run as a user runs it from a shell.

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "common/this_binary.h"

namespace unthrottle::study {

inline std::string Slurp(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

inline std::filesystem::path Unthrottle() { return ThisBinaryDir() / "unthrottle"; }

// Runs `unthrottle <args>` with its output in `log`; returns its exit status.
inline int RunUnthrottle(const std::string& args, const std::filesystem::path& log) {
  const std::string command = Unthrottle().string() + " " + args + " > " + log.string() + " 2>&1";
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// Starts `unthrottle <args>` (output in `log`) as a child process of its own, so that the test
// can signal it as Ctrl-C would; returns its pid (waitpid it), or -1.
inline pid_t StartUnthrottle(const std::string& args, const std::filesystem::path& log) {
  const pid_t child = fork();
  if (child != 0) return child;
  const std::string command =
      "exec " + Unthrottle().string() + " " + args + " > " + log.string() + " 2>&1";
  execl("/bin/sh", "sh", "-c", command.c_str(), static_cast<char*>(nullptr));
  _exit(127);
}

}  // namespace unthrottle::study
