// unthrottle-bench-pendulum: wall time of SAC training on Pendulum-v1 through the real
// system, the standard benchmark's shape: one actor, lockstep (one update per step, the
// policy updated after every step), docs/ALGORITHM.md's defaults unless flags change them.
// It times a whole `unthrottle run` process, as a user meets it: start-up (loading, DDS
// discovery), the run, and the exit (final checkpoint, acknowledgements) are all in the
// process's wall time, and the run's own wall time is printed beside it. The final
// evaluation's return (10 fixed starts) is shown so that a fast but broken run is visible.
//
//   unthrottle-bench-pendulum [--steps 20000] [--batch 256] [--learning-starts 1000]
//                             [--mode embedded|serial|process] [--backend eigen|torch]
//
// The small configuration of the C++ single-loop libraries: --batch 100 --learning-starts 100.

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <regex>
#include <string>
#include <vector>

#include "common/child_process.h"
#include "common/run_config.h"
#include "common/this_binary.h"
#include "deploy/curve_file.h"

int main(int argc, char** argv) {
  using namespace unthrottle;
  CLI::App app{"wall time of a whole `unthrottle run` training SAC on Pendulum-v1"};
  const config::RunConfig defaults = [] {
    config::RunConfig config;
    config.mutable_env()->set_name("pendulum");
    return config;
  }();
  int64_t steps = 20000;
  uint64_t seed = 1;
  int batch = defaults.sac().batch_size();
  int64_t learning_starts = defaults.replay().learning_starts();
  std::string backend = defaults.sac().backend();
  std::string mode = defaults.mode();
  app.add_option("--steps", steps, "environment steps (one update each after learning_starts)")
      ->capture_default_str();
  app.add_option("--batch", batch, "sac.batch_size")->capture_default_str();
  app.add_option("--learning-starts", learning_starts, "replay.learning_starts")
      ->capture_default_str();
  app.add_option("--mode", mode, "embedded | serial | process")->capture_default_str();
  app.add_option("--backend", backend, "learner backend: eigen | torch")->capture_default_str();
  app.add_option("--seed", seed, "run seed")->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  const std::filesystem::path cli = ThisBinaryDir() / "unthrottle";
  const std::filesystem::path out = "/tmp/unthrottle-bench-pendulum-" + std::to_string(getpid());
  const std::vector<std::string> command = {
      cli.string(),
      "run",
      "--set",
      "env.name=\"pendulum\"",
      "--set",
      "seed=" + std::to_string(seed),
      "--set",
      "total_steps=" + std::to_string(steps),
      "--set",
      "eval.eval_every=" + std::to_string(steps),
      "--set",
      "sac.batch_size=" + std::to_string(batch),
      "--set",
      "replay.learning_starts=" + std::to_string(learning_starts),
      "--set",
      "sac.backend=\"" + backend + "\"",
      "--set",
      "mode=\"" + mode + "\"",
      "--set",
      "output_dir=\"" + out.string() + "\""};
  const char* coretype = std::getenv("OPENBLAS_CORETYPE");
  const auto hidden = HiddenSizes(defaults.sac());
  std::cout << "backend " << backend << ", mode " << mode << ", hidden [" << hidden.at(0)
            << ", " << hidden.at(1) << "], batch " << batch << ", learning_starts "
            << learning_starts << ", " << steps << " steps, OPENBLAS_CORETYPE "
            << (coretype ? coretype : "(unset)") << "\n$";
  for (const std::string& word : command) std::cout << " " << word;
  std::cout << std::endl;

  const auto started = std::chrono::steady_clock::now();
  ChildProcess run(command);
  const ChildProcess::Outcome outcome = run.Finish(std::chrono::minutes(30));
  const double process_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  // The CLI's last words: "run complete in <wall> s: <run folder>".
  std::smatch found;
  const std::regex complete(R"(run complete in ([0-9.]+) s: (\S+))");
  if (outcome.status != 0 || !std::regex_search(outcome.output, found, complete)) {
    std::cerr << "the run did not complete (status "
              << (outcome.status ? std::to_string(*outcome.status) : "killed") << "):\n"
              << outcome.output;
    return 1;
  }
  const double run_s = std::stod(found[1]);
  const Curve curve = deploy::ReadCurve(std::filesystem::path(found[2].str()) / "curve.csv");
  const double final_return = curve.rows.empty() ? 0.0 : curve.rows.back().metrics().at("return");
  std::cout << std::fixed << std::setprecision(2) << "process wall " << process_s
            << " s (the run " << run_s << " s, start-up and exit " << process_s - run_s
            << " s), CPU " << outcome.cpu_seconds << " s, " << std::setprecision(0)
            << steps / run_s << " steps/s in the run, final return " << std::setprecision(1)
            << final_return << "\n";
  std::filesystem::remove_all(out);
  return 0;
}
