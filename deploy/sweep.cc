#include "deploy/sweep.h"

#include <chrono>
#include <cmath>
#include <exception>
#include <iomanip>
#include <mutex>
#include <thread>

namespace unthrottle::deploy {
namespace {

using Clock = std::chrono::steady_clock;

std::string FormatDuration(double seconds) {
  const long total = std::lround(std::max(0.0, seconds));
  std::ostringstream out;
  if (total >= 3600) out << total / 3600 << "h";
  if (total >= 60) out << std::setw(total >= 3600 ? 2 : 1) << std::setfill('0') << (total / 60) % 60 << "m";
  out << std::setw(total >= 60 ? 2 : 1) << std::setfill('0') << total % 60 << "s";
  return out.str();
}

}  // namespace

std::vector<SweepResult> RunSweep(const std::vector<SweepRun>& runs, const SweepOptions& options) {
  std::vector<SweepResult> results(runs.size());
  std::vector<uint64_t> steps(runs.size(), 0);
  uint64_t total_budget = 0;
  for (const auto& run : runs) total_budget += run.config.total_steps();

  std::mutex mutex;
  size_t next = 0;
  size_t done = 0;
  std::exception_ptr failure;
  std::string failed_label;
  std::atomic<bool> stop_all{false};
  const auto started = Clock::now();

  auto worker = [&] {
    for (;;) {
      size_t index;
      {
        std::lock_guard<std::mutex> lock(mutex);
        if (next >= runs.size() || failure) return;
        index = next++;
      }
      LaunchOptions launch;
      launch.config = runs[index].config;
      launch.run_dir = runs[index].run_dir;
      launch.interrupt = &stop_all;
      launch.on_progress = [&, index](const RunProgress& progress) {
        std::lock_guard<std::mutex> lock(mutex);
        steps[index] = progress.env_steps;
      };
      try {
        RunOutcome outcome = LaunchRun(launch);
        std::lock_guard<std::mutex> lock(mutex);
        steps[index] = runs[index].config.total_steps();
        results[index] = SweepResult{runs[index], std::move(outcome)};
        ++done;
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex);
        if (!failure) {
          failure = std::current_exception();
          failed_label = runs[index].label;
        }
        stop_all = true;
        return;
      }
    }
  };

  const int jobs = std::max(1, std::min<int>(options.jobs, static_cast<int>(runs.size())));
  std::vector<std::thread> workers;
  for (int i = 0; i < jobs; ++i) workers.emplace_back(worker);

  auto last_line = Clock::now();
  for (;;) {
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    if (options.interrupt && options.interrupt->load()) stop_all = true;
    std::lock_guard<std::mutex> lock(mutex);
    const bool finished = done == runs.size() || failure || stop_all;
    if (options.progress && (finished || Clock::now() - last_line > std::chrono::seconds(5))) {
      uint64_t collected = 0;
      for (uint64_t s : steps) collected += s;
      const double elapsed = std::chrono::duration<double>(Clock::now() - started).count();
      const double rate = elapsed > 0 ? collected / elapsed : 0;
      const double left = rate > 0 ? (total_budget - collected) / rate : 0;
      *options.progress << "[study] runs " << done << "/" << runs.size() << "  steps "
                        << collected << "/" << total_budget << "  " << std::fixed
                        << std::setprecision(0) << rate << " steps/s  elapsed "
                        << FormatDuration(elapsed) << "  left ~" << FormatDuration(left)
                        << std::endl;
      last_line = Clock::now();
    }
    if (finished) break;
  }
  for (auto& thread : workers) thread.join();
  if (failure) {
    try {
      std::rethrow_exception(failure);
    } catch (const std::exception& error) {
      throw std::runtime_error("run \"" + failed_label + "\" failed: " + error.what());
    }
  }
  return results;
}

}  // namespace unthrottle::deploy
