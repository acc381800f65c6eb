#include "tools/cli/bench_command.h"

#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <stdexcept>

#include "common/this_binary.h"

namespace unthrottle::tools {
namespace {

const std::vector<std::string> kBenchmarks = {"transport", "update", "e2e", "pendulum",
                                              "drive-study"};

}  // namespace

void AddBenchOptions(CLI::App& command, BenchOptions& options) {
  command.add_option("name", options.name, "transport | update | e2e | pendulum | drive-study")
      ->required()
      ->check(CLI::IsMember(kBenchmarks));
  command.add_option("args", options.args, "arguments passed to the benchmark (after --)");
  command.footer("Each benchmark prints its figures and the baseline it compares against.");
}

int RunBenchCommand(const BenchOptions& options, const char* argv0) {
  std::filesystem::path dir;
  try {
    dir = ThisBinaryDir();
  } catch (const std::runtime_error&) {
    dir = std::filesystem::path(argv0).parent_path();  // no /proc: where the shell found it
  }
  const std::string executable = (dir / ("unthrottle-bench-" + options.name)).string();
  std::vector<std::string> args{executable};
  args.insert(args.end(), options.args.begin(), options.args.end());
  std::vector<char*> argv;
  for (auto& arg : args) argv.push_back(arg.data());
  argv.push_back(nullptr);
  execv(executable.c_str(), argv.data());
  std::cerr << "bench: cannot run " << executable << ": " << std::strerror(errno) << "\n";
  return 1;
}

}  // namespace unthrottle::tools
