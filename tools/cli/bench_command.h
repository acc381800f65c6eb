#pragma once
// `unthrottle bench NAME [ARGS...]`: runs the benchmark executable unthrottle-bench-NAME.

#include <CLI/CLI.hpp>

#include <string>
#include <vector>

namespace unthrottle::tools {

struct BenchOptions {
  std::string name;
  std::vector<std::string> args;
};

void AddBenchOptions(CLI::App& command, BenchOptions& options);
// Replaces this process with the benchmark; returns only on failure.
int RunBenchCommand(const BenchOptions& options, const char* argv0);

}  // namespace unthrottle::tools
