// unthrottle-bench-update: gradient updates per second of the learner backends, for the toy
// and the driving network sizes and each arm, on random batches (pre-generated, so only the
// updates are timed). Prints the BLAS the process really uses beside the figures.
//
//   unthrottle-bench-update [--backend torch|eigen|both] [--seconds 5] [--threads 1,2]
//                           [--sizes toy,driving] [--arms baseline,gated,ungated]
//
// updates/cpu-s divides by the timing thread's CPU time: with one thread it is the figure to
// compare on a shared machine, where wall-clock rates also measure the neighbours. With
// "both" (the default) each case runs on LibTorch and then on Eigen, back to back so that the
// two see the same neighbours, and the table gives eigen/torch, the ratio of updates/cpu-s
// (of wall-clock updates/s for rows with more than one thread).
//
// The floor: the multiply-accumulates of one update's dense layers (UpdateMacs) at the rate
// the Eigen backend's products reach at the same layer shapes on one thread, i.e. the
// updates/s an implementation that did nothing but those products would reach. eigen/floor
// is the Eigen backend's updates/cpu-s against it.

#include <fmt/format.h>
#include <time.h>

#include <CLI/CLI.hpp>
#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "common/run_config.h"
#include "common/seeding.h"
#include "learner/backend.h"
#include "learner/blas_info.h"
#include "learner/eigen/gemm.h"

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
  auto fill = [](std::vector<float>& column, int count, auto draw) {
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

// (in, out) of each dense layer: obs -> hidden... -> the heads (mu and log_std, 2A outputs) for
// the actor; obs + A -> hidden... -> 1 for one critic.
std::vector<std::pair<int, int>> Layers(const Size& size, bool actor) {
  std::vector<std::pair<int, int>> layers;
  int in = actor ? size.obs_dim : size.obs_dim + size.act_dim;
  for (int out : size.hidden) {
    layers.emplace_back(in, out);
    in = out;
  }
  layers.emplace_back(in, actor ? 2 * size.act_dim : 1);
  return layers;
}

double Macs(const std::vector<std::pair<int, int>>& layers, size_t from = 0) {
  double macs = 0;
  for (size_t i = from; i < layers.size(); ++i) macs += double(layers[i].first) * layers[i].second;
  return macs;
}

// Multiply-accumulates of one update (docs/ALGORITHM.md section 1, steps 2-7), per sample times the
// batch: a forward pass costs Macs, the weight gradient as much again, the gradient to a
// layer's input as much for every layer but the first (and for the critics' first layer only
// its action columns, when the actor needs dQ/da). Both critics are counted in every
// backward pass, as a batched dense implementation must.
double UpdateMacs(const Size& size, const Arm& arm) {
  const auto actor = Layers(size, /*actor=*/true);
  const auto critic = Layers(size, /*actor=*/false);
  const double f = Macs(actor), c = Macs(critic), c_inner = Macs(critic, 1);
  const double c_to_action = c_inner + double(size.act_dim) * size.hidden.front();
  const double target = f + 2 * c;                         // pi(s'), both target critics
  const double critic_loss = 2 * c + 2 * c + 2 * c_inner;  // forward, weights, inner inputs
  const double actor_loss = f + 2 * c + 2 * c_to_action + f + Macs(actor, 1);
  const double bypass = arm.bypass_off ? 0 : 2 * c + 2 * c_to_action;  // Q at a_mu, dQ/da
  return size.batch * (target + critic_loss + actor_loss + bypass);
}

double CpuSeconds(clockid_t clock) {
  timespec now{};
  clock_gettime(clock, &now);
  return static_cast<double>(now.tv_sec) + 1e-9 * static_cast<double>(now.tv_nsec);
}

// All work of a one-thread backend runs on the calling thread.
double ThreadCpuSeconds() { return CpuSeconds(CLOCK_THREAD_CPUTIME_ID); }

// A backend on several threads: the whole process's CPU time (this benchmark runs nothing else).
double ProcessCpuSeconds() { return CpuSeconds(CLOCK_PROCESS_CPUTIME_ID); }

// Multiply-accumulates per second of the Eigen backend's products (learner/eigen/gemm.h: its
// 64-row kernel at the toy width, Eigen's gebp otherwise) on one thread at the update's layer
// shapes: row-major (out x in) weights times column-major (in x batch) activations, as the
// backend multiplies. Per CPU-second of the calling thread, like the backends' updates/cpu-s.
double GemmMacsPerSecond(const Size& size, double seconds) {
  using RowMajor = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  std::vector<std::pair<int, int>> layers = Layers(size, true);
  for (const auto& layer : Layers(size, false)) layers.push_back(layer);
  std::vector<RowMajor> weights;
  std::vector<Eigen::MatrixXf> inputs, outputs;
  Eigen::Index largest = 0;
  for (const auto& [in, out] : layers) {
    weights.push_back(RowMajor::Random(out, in));
    inputs.push_back(Eigen::MatrixXf::Random(in, size.batch));
    outputs.push_back(Eigen::MatrixXf::Zero(out, size.batch));
    largest = std::max<Eigen::Index>(largest, std::max(in, out) * std::max(in, size.batch));
  }
  eigen::GemmWorkspace workspace;
  workspace.Reserve(largest);
  const double macs_per_round = size.batch * Macs(layers);
  const double start = ThreadCpuSeconds();
  int rounds = 0;
  double elapsed = 0;
  while (elapsed < seconds) {
    for (size_t i = 0; i < layers.size(); ++i)
      eigen::Gemm(weights[i], inputs[i], outputs[i], /*accumulate=*/false, workspace);
    ++rounds;
    elapsed = ThreadCpuSeconds() - start;
  }
  volatile float sink = outputs.back()(0, 0);
  (void)sink;
  return rounds * macs_per_round / elapsed;
}

struct Result {
  double updates_per_s;  // wall clock
  // CPU time: this thread's on one thread (robust to a shared, busy machine), the process's
  // on more.
  double updates_per_cpu_s;
  double ms_per_update;
  double mask_frac;
};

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
  const auto cpu_seconds = threads > 1 ? ProcessCpuSeconds : ThreadCpuSeconds;
  const auto start = Clock::now();
  const double cpu_start = cpu_seconds();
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
  const double cpu = cpu_seconds() - cpu_start;
  return {updates / elapsed, updates / cpu, 1e3 * elapsed / updates, mask_frac / updates};
}

// The entries of `all` named in `names`, in the order of `names` (CLI11 has checked them).
template <class Entry>
std::vector<Entry> Pick(const std::vector<Entry>& all, const std::vector<std::string>& names) {
  std::vector<Entry> picked;
  for (const std::string& name : names)
    for (const Entry& entry : all)
      if (name == entry.name) picked.push_back(entry);
  return picked;
}

}  // namespace
}  // namespace unthrottle::learner

int main(int argc, char** argv) {
  using namespace unthrottle::learner;
  CLI::App app{"Learner updates per second, per network size and arm"};
  std::string backend = "both";
  double seconds = 5;
  std::vector<int> thread_counts = {1, 2};
  app.add_option("--backend", backend, "learner backend (sac.backend), or both side by side")
      ->check(CLI::IsMember({"torch", "eigen", "both"}));
  app.add_option("--seconds", seconds, "timed seconds per case (after 200 warm-up updates)");
  app.add_option("--threads", thread_counts, "sac.num_threads values, each a row")->delimiter(',');
  std::vector<std::string> size_names = {"toy", "driving"};
  std::vector<std::string> arm_names = {"baseline", "gated", "ungated"};
  app.add_option("--sizes", size_names, "network sizes to run, in this order")
      ->delimiter(',')
      ->check(CLI::IsMember({"toy", "driving"}));
  app.add_option("--arms", arm_names, "arms to run, in this order")
      ->delimiter(',')
      ->check(CLI::IsMember({"baseline", "gated", "ungated"}));
  CLI11_PARSE(app, argc, argv);
  const bool both = backend == "both";
  const std::vector<std::string> backends =
      both ? std::vector<std::string>{"torch", "eigen"} : std::vector<std::string>{backend};

  const std::vector<Size> all_sizes = {{"toy", 2, 1, {64, 64}, 256},
                                       {"driving", 259, 2, {256, 256}, 256}};
  const std::vector<Arm> all_arms = {
      {"baseline", true, 0.9, 0.001}, {"gated", false, 0.9, 0.001}, {"ungated", false, 0.0, 0.0}};
  const std::vector<Size> sizes = Pick(all_sizes, size_names);
  const std::vector<Arm> arms = Pick(all_arms, arm_names);
  std::vector<std::string> rows;
  std::vector<std::string> floors;
  // The eigen backend's wall-clock rate per size, arm and thread count, and its one-thread floor.
  struct Scaling {
    std::string size, arm;
    double floor;
    std::vector<std::pair<int, double>> rates;
  };
  std::vector<Scaling> scaling;
  try {
    for (const Size& size : sizes) {
      const double gemm = GemmMacsPerSecond(size, seconds);
      for (const Arm& arm : arms) {
        const double macs = UpdateMacs(size, arm);
        const double floor = gemm / macs;
        floors.push_back(fmt::format("{:<8} {:<9} {:>12.3f} {:>12.2f} {:>12.1f}", size.name,
                                     arm.name, macs / 1e6, gemm / 1e9, floor));
        if (backends.back() == "eigen") scaling.push_back({size.name, arm.name, floor, {}});
        for (int threads : thread_counts) {
          std::vector<Result> results;
          for (const std::string& name : backends)
            results.push_back(Measure(name, threads, size, arm, seconds));
          std::string row = fmt::format(
              "{:<8} {:>4} {:>4} {:>10} {:>5} {:<9} {:>7}", size.name, size.obs_dim, size.act_dim,
              fmt::format("{}", fmt::join(size.hidden, "x")), size.batch, arm.name, threads);
          for (const Result& result : results)
            row += fmt::format(" {:>10.1f} {:>13.1f} {:>10.3f} {:>9.3f}", result.updates_per_s,
                               result.updates_per_cpu_s, result.ms_per_update, result.mask_frac);
          // The timing thread's CPU time leaves out LibTorch's other threads: with more than
          // one, compare wall-clock rates.
          const auto rate = [threads](const Result& result) {
            return threads > 1 ? result.updates_per_s : result.updates_per_cpu_s;
          };
          if (both) row += fmt::format(" {:>11.2f}", rate(results[1]) / rate(results[0]));
          if (backends.back() == "eigen") {
            row += fmt::format(" {:>11.2f}", results.back().updates_per_cpu_s / floor);
            scaling.back().rates.emplace_back(threads, results.back().updates_per_s);
          }
          rows.push_back(row);
          std::fprintf(stderr, "%s\n", rows.back().c_str());
        }
      }
    }
  } catch (const std::exception& error) {
    std::fprintf(stderr, "unthrottle-bench-update: %s\n", error.what());
    return 1;
  }
  // After the backends ran, so that every library they load is mapped.
  std::printf("backend: %s, %.1f s per case, %d cores\n%s\n\n", backend.c_str(), seconds,
              unthrottle::MachineCores(), FormatBlasInfo(DescribeBlas()).c_str());
  std::printf(
      "floor: one update's dense-layer multiply-accumulates at the rate of the eigen backend's "
      "products (learner/eigen/gemm.h), one thread\n%-8s %-9s %12s %12s %12s\n",
      "size", "arm", "MMAC/update", "GEMM GMAC/s", "updates/s");
  for (const auto& line : floors) std::printf("%s\n", line.c_str());
  std::printf("\n");
  std::string header = fmt::format("{:<8} {:>4} {:>4} {:>10} {:>5} {:<9} {:>7}", "size", "obs",
                                   "act", "hidden", "batch", "arm", "threads");
  std::string groups(header.size(), ' ');
  for (const std::string& name : backends) {
    const std::string columns = fmt::format(" {:>10} {:>13} {:>10} {:>9}", "updates/s",
                                            "updates/cpu-s", "ms/update", "mask_frac");
    groups += fmt::format(" {:-^{}}", " " + name + " ", columns.size() - 1);
    header += columns;
  }
  if (both) header += fmt::format(" {:>11}", "eigen/torch");
  if (backends.back() == "eigen") header += fmt::format(" {:>11}", "eigen/floor");
  if (both) std::printf("%s\n", groups.c_str());
  std::printf("%s\n", header.c_str());
  for (const auto& row : rows) std::printf("%s\n", row.c_str());
  if (!scaling.empty() && thread_counts.size() > 1) {
    // Wall clock, so the machine should be otherwise idle; the floor of T threads is T times
    // the one-thread floor (the GEMM rate measured above, on one core).
    std::printf(
        "\neigen on more threads (wall clock; floor x T = T times the one-thread floor)\n"
        "%-8s %-9s %7s %10s %10s %9s %10s %11s\n",
        "size", "arm", "threads", "updates/s", "1 thread", "speed-up", "floor x T", "rate/floor");
    for (const Scaling& entry : scaling) {
      const auto single = std::find_if(entry.rates.begin(), entry.rates.end(),
                                       [](const auto& rate) { return rate.first == 1; });
      if (single == entry.rates.end()) continue;
      const double one = single->second;
      for (const auto& [threads, rate] : entry.rates) {
        if (threads == 1) continue;
        std::printf("%-8s %-9s %7d %10.1f %10.1f %8.2fx %10.1f %11.2f\n", entry.size.c_str(),
                    entry.arm.c_str(), threads, rate, one, rate / one, threads * entry.floor,
                    rate / (threads * entry.floor));
      }
    }
  }
  return 0;
}
