// unthrottle-bench-update: gradient updates per second of a learner backend, for the toy and
// the driving network sizes and each arm, on random batches (pre-generated, so only the
// updates are timed). Prints the BLAS the process really uses beside the figures.
//
//   unthrottle-bench-update [--backend torch] [--seconds 5] [--threads 1]
//
// updates/cpu-s divides by the timing thread's CPU time: with one thread it is the figure to
// compare on a shared machine, where wall-clock rates also measure the neighbours.

#include <fmt/format.h>
#include <time.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "common/seeding.h"
#include "learner/backend.h"
#include "learner/blas_info.h"

namespace unthrottle::learner {
namespace {

struct Size {
  const char* name;
  int obs_dim, act_dim;
  std::vector<int> hidden;
  int batch;
};

struct Arm {
  const char* name;
  bool bypass_off;
  double a_on, delta;
};

struct Batch {
  std::vector<float> obs, action, reward, next_obs, terminated, blame;
  BatchView view(int size) const {
    return {size,          obs.data(),      action.data(),
            reward.data(), next_obs.data(), terminated.data(),
            blame.data()};
  }
};

Batch RandomBatch(Rng& rng, const Size& size) {
  Batch batch;
  auto fill = [&rng](std::vector<float>& column, int count, auto draw) {
    column.resize(count);
    for (float& value : column) value = static_cast<float>(draw());
  };
  const int b = size.batch;
  fill(batch.obs, b * size.obs_dim, [&] { return rng.Normal(); });
  fill(batch.action, b * size.act_dim, [&] { return rng.Uniform(-1, 1); });
  fill(batch.reward, b, [&] { return rng.Normal(); });
  fill(batch.next_obs, b * size.obs_dim, [&] { return rng.Normal(); });
  fill(batch.terminated, b, [&] { return rng.Uniform() < 0.01 ? 1.0 : 0.0; });
  fill(batch.blame, b * size.act_dim, [] { return 1.0; });
  return batch;
}

struct Result {
  double updates_per_s;      // wall clock
  double updates_per_cpu_s;  // this thread's CPU time: robust to a shared, busy machine
  double ms_per_update;
  double mask_frac;
};

// All work of a one-thread backend runs on the calling thread.
double ThreadCpuSeconds() {
  timespec now{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &now);
  return static_cast<double>(now.tv_sec) + 1e-9 * static_cast<double>(now.tv_nsec);
}

Result Measure(const std::string& backend, int threads, const Size& size, const Arm& arm,
               double seconds) {
  config::SacConfig sac;
  sac.set_backend(backend);
  sac.set_num_threads(threads);
  for (int layer : size.hidden) sac.add_hidden(layer);
  sac.set_batch_size(size.batch);
  sac.set_bypass_off(arm.bypass_off);
  sac.set_a_on(arm.a_on);
  sac.set_delta(arm.delta);
  auto learner = MakeLearnerBackend(size.obs_dim, size.act_dim, sac, /*run_seed=*/1);
  Rng rng(2);
  std::vector<Batch> batches;
  for (int i = 0; i < 16; ++i) batches.push_back(RandomBatch(rng, size));

  using Clock = std::chrono::steady_clock;
  for (int i = 0; i < 200; ++i) learner->Update(batches[i % batches.size()].view(size.batch));
  const auto start = Clock::now();
  const double cpu_start = ThreadCpuSeconds();
  int updates = 0;
  double mask_frac = 0;
  double elapsed = 0;
  while (elapsed < seconds) {
    const UpdateDiagnostics report =
        learner->Update(batches[updates % batches.size()].view(size.batch));
    if (report.bypass) mask_frac += report.dims[0].mask_frac;
    ++updates;
    elapsed = std::chrono::duration<double>(Clock::now() - start).count();
  }
  const double cpu = ThreadCpuSeconds() - cpu_start;
  return {updates / elapsed, updates / cpu, 1e3 * elapsed / updates, mask_frac / updates};
}

}  // namespace
}  // namespace unthrottle::learner

int main(int argc, char** argv) {
  using namespace unthrottle::learner;
  CLI::App app{"Learner updates per second, per network size and arm"};
  std::string backend = "torch";
  double seconds = 5;
  int threads = 1;
  app.add_option("--backend", backend, "learner backend (sac.backend)");
  app.add_option("--seconds", seconds, "timed seconds per case (after 200 warm-up updates)");
  app.add_option("--threads", threads, "sac.num_threads");
  CLI11_PARSE(app, argc, argv);

  const std::vector<Size> sizes = {{"toy", 2, 1, {64, 64}, 256},
                                   {"driving", 259, 2, {256, 256}, 256}};
  const std::vector<Arm> arms = {
      {"baseline", true, 0.9, 0.001}, {"gated", false, 0.9, 0.001}, {"ungated", false, 0.0, 0.0}};
  std::vector<std::string> rows;
  try {
    for (const Size& size : sizes) {
      for (const Arm& arm : arms) {
        const Result result = Measure(backend, threads, size, arm, seconds);
        rows.push_back(fmt::format(
            "{:<8} {:>4} {:>4} {:>10} {:>5} {:<9} {:>10.1f} {:>13.1f} {:>10.3f} {:>9.3f}",
            size.name, size.obs_dim, size.act_dim, fmt::format("{}", fmt::join(size.hidden, "x")),
            size.batch, arm.name, result.updates_per_s, result.updates_per_cpu_s,
            result.ms_per_update, result.mask_frac));
        std::fprintf(stderr, "%s\n", rows.back().c_str());
      }
    }
  } catch (const std::exception& error) {
    std::fprintf(stderr, "unthrottle-bench-update: %s\n", error.what());
    return 1;
  }
  // After the backends ran, so that every library they load is mapped.
  std::printf("backend: %s, threads: %d, %.1f s per case\n%s\n\n", backend.c_str(), threads,
              seconds, FormatBlasInfo(DescribeBlas()).c_str());
  std::printf("%-8s %4s %4s %10s %5s %-9s %10s %13s %10s %9s\n", "size", "obs", "act", "hidden",
              "batch", "arm", "updates/s", "updates/cpu-s", "ms/update", "mask_frac");
  for (const auto& row : rows) std::printf("%s\n", row.c_str());
  return 0;
}
