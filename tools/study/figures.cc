#include "tools/study/figures.h"

#include <fmt/format.h>
#include <spawn.h>
#include <sys/wait.h>

#include <cerrno>
#include <cstdlib>
#include <vector>

extern char** environ;

namespace unthrottle::study {
namespace {

// plot_study.py exits with this, silently, when matplotlib cannot be imported.
constexpr int kNoMatplotlib = 3;

struct Outcome {
  bool started = false;
  int exit_status = -1;  // -1: killed by a signal
};

Outcome Spawn(const std::vector<std::string>& args) {
  std::vector<char*> argv;
  for (const std::string& arg : args) argv.push_back(const_cast<char*>(arg.c_str()));
  argv.push_back(nullptr);
  pid_t pid = 0;
  Outcome outcome;
  if (posix_spawnp(&pid, argv[0], nullptr, nullptr, argv.data(), environ) != 0) return outcome;
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  outcome.started = true;
  if (WIFEXITED(status)) outcome.exit_status = WEXITSTATUS(status);
  return outcome;
}

}  // namespace

std::string RunFigureScript(const std::string& name, const std::vector<std::string>& args) {
  const std::filesystem::path script = std::filesystem::path(UNTHROTTLE_FIGURES_DIR) / name;
  if (!std::filesystem::exists(script)) {
    return "the plot script " + script.string() + " is missing";
  }
  std::vector<std::string> interpreters;
  if (const char* chosen = std::getenv("UNTHROTTLE_PYTHON"); chosen && *chosen) {
    interpreters.push_back(chosen);
  } else {
    interpreters = {"python3", "/usr/bin/python3"};
  }
  std::string tried;
  for (const std::string& python : interpreters) {
    std::vector<std::string> command = {python, script.string()};
    command.insert(command.end(), args.begin(), args.end());
    const Outcome outcome = Spawn(command);
    if (outcome.started && outcome.exit_status == 0) return "";
    if (!tried.empty()) tried += "; ";
    if (!outcome.started || outcome.exit_status == 127) {
      tried += python + ": not found";
    } else if (outcome.exit_status == kNoMatplotlib) {
      tried += python + ": no matplotlib";
    } else {
      // The script ran and failed on its own terms; another interpreter would too.
      return fmt::format("{} {} failed (exit status {})", python, script.string(),
                         outcome.exit_status);
    }
  }
  return "no Python with matplotlib (" + tried +
         "); install python3-matplotlib or set UNTHROTTLE_PYTHON";
}

std::string DrawStudyFigure(const FigureRequest& request) {
  return RunFigureScript(
      "plot_study.py",
      {"--series", request.series_csv.string(), "--out", request.output_png.string(),
       "--baseline", request.baseline_arm, "--arm", request.bypass_arm, "--reference",
       fmt::format("{}", request.reference_return), "--title", request.title});
}

}  // namespace unthrottle::study
