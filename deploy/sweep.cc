#include "deploy/sweep.h"

#include <google/protobuf/util/message_differencer.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <iomanip>
#include <optional>
#include <thread>

#include "common/mutex.h"
#include "common/run_config.h"
#include "common/seconds.h"
#include "deploy/curve_file.h"
#include "deploy/run_folder.h"

namespace unthrottle::deploy {
namespace {

using Clock = std::chrono::steady_clock;

std::string FormatDuration(double seconds) {
  const long total = std::lround(std::max(0.0, seconds));
  std::ostringstream out;
  if (total >= 3600) out << total / 3600 << "h";
  if (total >= 60)
    out << std::setw(total >= 3600 ? 2 : 1) << std::setfill('0') << (total / 60) % 60 << "m";
  out << std::setw(total >= 60 ? 2 : 1) << std::setfill('0') << total % 60 << "s";
  return out.str();
}

// What the workers and the progress loop share.
struct Shared {
  Mutex mutex;
  size_t next UNTHROTTLE_GUARDED_BY(mutex) = 0;  // the next run to start
  size_t done UNTHROTTLE_GUARDED_BY(mutex) = 0;
  std::vector<uint64_t> steps UNTHROTTLE_GUARDED_BY(mutex);  // per run, the latest progress
  // Per run, its steps before this sweep (a completed run's budget, a resumed run's first
  // progress), which the rate leaves out; nullopt until known.
  std::vector<std::optional<uint64_t>> earlier_steps UNTHROTTLE_GUARDED_BY(mutex);
  std::vector<SweepResult> results UNTHROTTLE_GUARDED_BY(mutex);
  std::exception_ptr failure UNTHROTTLE_GUARDED_BY(mutex);  // the first run that failed
  std::string failed_label UNTHROTTLE_GUARDED_BY(mutex);
};

// What the run's folder holds of it: nothing yet, a run to continue, or the finished run;
// with its config.txtpb, read once, when there is one.
struct EarlierRun {
  SweepStart start = SweepStart::kFresh;
  std::optional<config::RunConfig> stored;
};

// Throws ConfigError when the folder holds a run of another configuration.
EarlierRun FindEarlierRun(const SweepRun& run, int jobs) {
  const std::filesystem::path stored_path = run.run_dir / "config.txtpb";
  if (!std::filesystem::exists(stored_path)) return {};
  const bool completed = FinalEvaluation(run.run_dir).has_value();
  // Saved state that cannot be resumed is an error (LoadRunForResume says why), not a reason
  // to remove it. Started but nothing saved: PrepareRunFolder clears it. A run to continue is
  // read as LaunchRun needs it, and handed to it (LaunchOptions::resume_config).
  const bool resumable = !completed && HoldsSavedState(run.run_dir);
  EarlierRun earlier{
      resumable   ? SweepStart::kResumed
      : completed ? SweepStart::kCompleted
                  : SweepStart::kFresh,
      resumable ? LoadRunForResume(run.run_dir) : LoadRunConfig(stored_path.string())};
  config::RunConfig stored = *earlier.stored;
  config::RunConfig wanted = ResolveRunConfig(run.config);
  ResolveLearnerThreads(wanted, jobs);
  // As PrepareRunFolder wrote it, every default set, so that a field left at its default
  // equals one written out.
  wanted = ParseRunConfig(FormatRunConfig(wanted), "the sweep's configuration");
  for (config::RunConfig* config : {&stored, &wanted}) {
    config->clear_run_id();
    config->mutable_sac()->clear_num_threads();
  }
  std::string difference;
  google::protobuf::util::MessageDifferencer differencer;
  differencer.ReportDifferencesToString(&difference);
  if (!differencer.Compare(stored, wanted)) {
    while (!difference.empty() && difference.back() == '\n') difference.pop_back();
    std::replace(difference.begin(), difference.end(), '\n', ';');
    throw ConfigError(run.run_dir.string() + " holds a run of another configuration than \"" +
                      run.label + "\" (its config.txtpb differs: " + difference +
                      "); remove the folder or choose another study folder");
  }
  return earlier;
}

RunOutcome ReadCompletedRun(const SweepRun& run, const config::RunConfig& stored) {
  RunOutcome outcome;
  outcome.run_dir = run.run_dir;
  outcome.run_id = stored.run_id();
  outcome.curve = ReadCurve(run.run_dir / "curve.csv").rows;
  outcome.completed = true;
  return outcome;
}

}  // namespace

std::vector<SweepResult> RunSweep(const std::vector<SweepRun>& runs, const SweepOptions& options) {
  Shared shared;
  {
    MutexLock lock(shared.mutex);
    shared.steps.assign(runs.size(), 0);
    shared.earlier_steps.assign(runs.size(), std::nullopt);
    shared.results.resize(runs.size());
  }
  uint64_t total_budget = 0;
  for (const auto& run : runs) total_budget += run.config.total_steps();
  std::atomic<bool> stop_all{false};
  const auto started = Clock::now();

  const int jobs = std::max(1, std::min<int>(options.jobs, static_cast<int>(runs.size())));
  auto worker = [&] {
    for (;;) {
      size_t index;
      {
        MutexLock lock(shared.mutex);
        // Once interrupted, a run not yet started stays unstarted: launched, it would only
        // be suspended seconds later, and resumed, not run whole, by the next invocation.
        if (shared.next >= runs.size() || shared.failure || stop_all) return;
        index = shared.next++;
      }
      LaunchOptions launch;
      launch.config = runs[index].config;
      launch.run_dir = runs[index].run_dir;
      launch.parallel_runs = jobs;
      launch.interrupt = &stop_all;
      launch.on_progress = [&, index](const RunProgress& progress) {
        MutexLock lock(shared.mutex);
        shared.steps[index] = progress.env_steps;
        if (!shared.earlier_steps[index]) shared.earlier_steps[index] = progress.env_steps;
      };
      try {
        const EarlierRun earlier = FindEarlierRun(runs[index], jobs);
        const SweepStart start = earlier.start;
        launch.resume = start == SweepStart::kResumed;
        if (launch.resume) launch.resume_config = earlier.stored;
        {
          MutexLock lock(shared.mutex);
          if (start == SweepStart::kFresh) shared.earlier_steps[index] = 0;
          if (start == SweepStart::kCompleted)
            shared.earlier_steps[index] = runs[index].config.total_steps();
        }
        RunOutcome outcome = start == SweepStart::kCompleted
                                 ? ReadCompletedRun(runs[index], *earlier.stored)
                                 : LaunchRun(launch);
        const double total_wall_s = RecordedWallSeconds(runs[index].run_dir);
        MutexLock lock(shared.mutex);
        if (outcome.completed) shared.steps[index] = runs[index].config.total_steps();
        shared.results[index] = SweepResult{runs[index], std::move(outcome), start, total_wall_s};
        ++shared.done;
      } catch (...) {
        MutexLock lock(shared.mutex);
        if (!shared.failure) {
          shared.failure = std::current_exception();
          shared.failed_label = runs[index].label;
        }
        stop_all = true;
        return;
      }
    }
  };

  std::vector<std::thread> workers;
  for (int i = 0; i < jobs; ++i) workers.emplace_back(worker);

  auto last_line = Clock::now();
  for (;;) {
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    if (options.interrupt && options.interrupt->load()) stop_all = true;
    MutexLock lock(shared.mutex);
    const bool finished = shared.done == runs.size() || shared.failure || stop_all;
    if (options.progress && (finished || Clock::now() - last_line > std::chrono::seconds(5))) {
      uint64_t collected = 0, collected_here = 0;
      for (size_t i = 0; i < runs.size(); ++i) {
        collected += shared.steps[i];
        collected_here +=
            shared.steps[i] -
            std::min(shared.steps[i], shared.earlier_steps[i].value_or(shared.steps[i]));
      }
      const double elapsed = Seconds(Clock::now() - started);
      const double rate = elapsed > 0 ? collected_here / elapsed : 0;
      const double left = rate > 0 ? (total_budget - collected) / rate : 0;
      *options.progress << "[study] runs " << shared.done << "/" << runs.size() << "  steps "
                        << collected << "/" << total_budget << "  " << std::fixed
                        << std::setprecision(0) << rate << " steps/s  elapsed "
                        << FormatDuration(elapsed) << "  left ~" << FormatDuration(left)
                        << std::endl;
      last_line = Clock::now();
    }
    if (finished) break;
  }
  for (auto& thread : workers) thread.join();
  MutexLock lock(shared.mutex);
  if (shared.failure) {
    try {
      std::rethrow_exception(shared.failure);
    } catch (const std::exception& error) {
      throw std::runtime_error("run \"" + shared.failed_label + "\" failed: " + error.what());
    }
  }
  return std::move(shared.results);
}

}  // namespace unthrottle::deploy
