// unthrottle-bench-update: gradient updates per second of the learner backends, for the toy
// and the driving network sizes and each arm, on random batches (pre-generated, so only the
// updates are timed). Prints the BLAS the process really uses beside the figures.
//
//   unthrottle-bench-update [--backend torch|eigen|both] [--seconds 5] [--round 0.25]
//                           [--threads 1,2] [--sizes toy,driving] [--arms baseline,gated,ungated]
//
// Every backend and thread count of a case (a size and an arm) runs in rounds of --round
// seconds, --seconds in all; the eigen backend's thread counts share the rounds, interleaved
// (1 2 2 1, 2 1 1 2, ...: see MeasureInterleaved): a neighbour on a shared machine that
// takes a core for a few seconds slows both thread counts' rounds alike, and the medians and
// the per-round speed-ups keep the comparison. On a quiet machine the median round is the
// steady rate of one long run. LibTorch's thread count is the process's, so its thread
// counts run one after the other.
//
// updates/cpu-s divides by the timing thread's CPU time: with one thread it is the figure to
// compare on a shared machine, where wall-clock rates also measure the neighbours. With
// "both" (the default) each case runs on LibTorch and then on Eigen, and the table gives
// eigen/torch, the ratio of updates/cpu-s (of the median wall-clock updates/s for rows with
// more than one thread).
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
#include <cmath>
#include <cstdio>
#include <memory>
#include <numeric>
#include <random>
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

// One backend on one thread count in a case: its learner and what its rounds measured.
struct Contender {
  std::string backend;
  int threads;
  std::unique_ptr<LearnerBackend> learner;
  std::vector<double> round_rates;  // wall-clock updates/s of each round, in round order
  int updates = 0;                  // timed updates over all rounds
  double cpu_s = 0;                 // their CPU time (see CpuSecondsOf)
  double mask_frac = 0;             // summed over the timed updates
};

// CPU time of the timing thread for one thread (robust to a shared, busy machine), of the
// whole process on more (its other threads are the backend's; this benchmark runs nothing
// else while a round is timed).
double CpuSecondsOf(const Contender& contender) {
  return contender.threads > 1 ? ProcessCpuSeconds() : ThreadCpuSeconds();
}

// Median and quartiles (linear interpolation between order statistics) of `values`.
struct Spread {
  double median = 0, q1 = 0, q3 = 0;
};
Spread Quartiles(std::vector<double> values) {
  if (values.empty()) return {};
  std::sort(values.begin(), values.end());
  const auto at = [&values](double fraction) {
    const double position = fraction * static_cast<double>(values.size() - 1);
    const size_t below = static_cast<size_t>(position);
    const size_t above = std::min(below + 1, values.size() - 1);
    return values[below] +
           (position - static_cast<double>(below)) * (values[above] - values[below]);
  };
  return {at(0.5), at(0.25), at(0.75)};
}

// How the contenders of a case share the clock: after kWarmupUpdates each, `rounds` rounds in
// which every contender runs for round_s of wall clock. Rounds come in pairs, the second in
// the reverse order of the first (A B, B A), so that a neighbour's load that rises or falls
// over a few rounds weighs on all contenders alike; each pair's first order is drawn at
// random (fixed seed), so that a neighbour with a period of its own (a progress line every
// second) cannot keep hitting the same contender. Each round starts with one untimed update
// (the caches then hold this learner's data and its pool is awake), so that on a quiet
// machine a round's rate is the steady rate a single long run measures.
constexpr int kWarmupUpdates = 200;

void MeasureInterleaved(std::vector<Contender>& contenders, const Size& size,
                        const std::vector<Batch>& batches, int rounds, double round_s) {
  const auto view = [&](int i) {
    return batches[static_cast<size_t>(i) % batches.size()].view(size.batch);
  };
  for (Contender& contender : contenders)
    for (int i = 0; i < kWarmupUpdates; ++i) contender.learner->Update(view(i));
  using Clock = std::chrono::steady_clock;
  std::mt19937 order_rng(/*seed=*/3);
  std::vector<size_t> order(contenders.size());
  std::iota(order.begin(), order.end(), 0);
  for (int round = 0; round < rounds; ++round) {
    if (round % 2 == 0)
      std::shuffle(order.begin(), order.end(), order_rng);
    else
      std::reverse(order.begin(), order.end());
    for (const size_t index : order) {
      Contender& contender = contenders[index];
      contender.learner->Update(view(contender.updates));
      const auto start = Clock::now();
      const double cpu_start = CpuSecondsOf(contender);
      int updates = 0;
      double elapsed = 0;
      while (elapsed < round_s) {
        const UpdateDiagnostics report =
            contender.learner->Update(view(contender.updates + updates));
        if (report.bypass) contender.mask_frac += report.dims[0].mask_frac;
        ++updates;
        elapsed = std::chrono::duration<double>(Clock::now() - start).count();
      }
      contender.cpu_s += CpuSecondsOf(contender) - cpu_start;
      contender.updates += updates;
      contender.round_rates.push_back(updates / elapsed);
    }
  }
}

std::unique_ptr<LearnerBackend> MakeLearner(const std::string& backend, int threads,
                                            const Size& size, const Arm& arm) {
  config::SacConfig sac;
  sac.set_backend(backend);
  sac.set_num_threads(threads);
  for (int layer : size.hidden) sac.add_hidden(layer);
  sac.set_batch_size(size.batch);
  sac.set_bypass_off(arm.bypass_off);
  sac.set_a_on(arm.a_on);
  sac.set_delta(arm.delta);
  return MakeLearnerBackend(size.obs_dim, size.act_dim, sac, /*run_seed=*/1);
}

// Round by round, a's rate over b's (two contenders of one case, measured in the same rounds).
std::vector<double> RoundRatios(const Contender& a, const Contender& b) {
  std::vector<double> ratios;
  for (size_t r = 0; r < a.round_rates.size(); ++r)
    ratios.push_back(a.round_rates[r] / b.round_rates[r]);
  return ratios;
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
  double seconds = 5, round_s = 0.25;
  std::vector<int> thread_counts = {1, 2};
  app.add_option("--backend", backend, "learner backend (sac.backend), or both side by side")
      ->check(CLI::IsMember({"torch", "eigen", "both"}));
  app.add_option("--seconds", seconds,
                 "timed seconds per backend and thread count in a case, in interleaved rounds")
      ->check(CLI::PositiveNumber);
  app.add_option("--round", round_s, "seconds of one round")->check(CLI::PositiveNumber);
  app.add_option("--threads", thread_counts, "sac.num_threads values, each a row")
      ->delimiter(',')
      ->check(CLI::Range(1, 64));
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
  const int rounds = std::max(1, static_cast<int>(std::lround(seconds / round_s)));
  const bool has_single = std::count(thread_counts.begin(), thread_counts.end(), 1) > 0;

  const std::vector<Size> all_sizes = {{"toy", 2, 1, {64, 64}, 256},
                                       {"driving", 259, 2, {256, 256}, 256}};
  const std::vector<Arm> all_arms = {
      {"baseline", true, 0.9, 0.001}, {"gated", false, 0.9, 0.001}, {"ungated", false, 0.0, 0.0}};
  const std::vector<Size> sizes = Pick(all_sizes, size_names);
  const std::vector<Arm> arms = Pick(all_arms, arm_names);
  std::vector<std::string> rows;
  std::vector<std::string> floors;
  // Every case's contenders (their learners released) and the eigen backend's one-thread floor.
  struct Case {
    const Size* size;
    const Arm* arm;
    double floor;
    std::vector<Contender> contenders;
    const Contender& Get(const std::string& name, int threads) const {
      return *std::find_if(contenders.begin(), contenders.end(), [&](const Contender& c) {
        return c.backend == name && c.threads == threads;
      });
    }
  };
  std::vector<Case> cases;
  try {
    for (const Size& size : sizes) {
      const double gemm = GemmMacsPerSecond(size, seconds);
      unthrottle::Rng rng(2);
      std::vector<Batch> batches;
      for (int i = 0; i < 16; ++i) batches.push_back(RandomBatch(rng, size));
      for (const Arm& arm : arms) {
        const double macs = UpdateMacs(size, arm);
        const double floor = gemm / macs;
        floors.push_back(fmt::format("{:<8} {:<9} {:>12.3f} {:>12.2f} {:>12.1f}", size.name,
                                     arm.name, macs / 1e6, gemm / 1e9, floor));
        Case& measured = cases.emplace_back(Case{&size, &arm, floor, {}});
        for (const std::string& name : backends) {
          // LibTorch's thread count is the process's (torch::set_num_threads): its learners
          // run one at a time, each in rounds of its own. The eigen backend's pools are its
          // learners' own: all its thread counts share the rounds.
          const bool together = name == "eigen";
          std::vector<Contender> group;
          for (int threads : thread_counts) {
            group.push_back({name, threads, MakeLearner(name, threads, size, arm), {}, 0, 0, 0});
            if (together && threads != thread_counts.back()) continue;
            MeasureInterleaved(group, size, batches, rounds, round_s);
            for (Contender& contender : group) {
              contender.learner.reset();
              measured.contenders.push_back(std::move(contender));
            }
            group.clear();
          }
        }
        for (int threads : thread_counts) {
          std::string row = fmt::format(
              "{:<8} {:>4} {:>4} {:>10} {:>5} {:<9} {:>7}", size.name, size.obs_dim, size.act_dim,
              fmt::format("{}", fmt::join(size.hidden, "x")), size.batch, arm.name, threads);
          for (const std::string& name : backends) {
            const Contender& contender = measured.Get(name, threads);
            const double rate = Quartiles(contender.round_rates).median;
            row += fmt::format(" {:>10.1f} {:>13.1f} {:>10.3f} {:>9.3f}", rate,
                               contender.updates / contender.cpu_s, 1e3 / rate,
                               contender.mask_frac / contender.updates);
          }
          if (both) {
            // The timing thread's CPU time leaves out LibTorch's other threads: with more than
            // one, compare wall-clock rates.
            const Contender& torch = measured.Get("torch", threads);
            const Contender& eigen = measured.Get("eigen", threads);
            row += fmt::format(" {:>11.2f}", threads > 1 ? Quartiles(eigen.round_rates).median /
                                                               Quartiles(torch.round_rates).median
                                                         : (eigen.updates / eigen.cpu_s) /
                                                               (torch.updates / torch.cpu_s));
          }
          if (backends.back() == "eigen") {
            const Contender& eigen = measured.Get("eigen", threads);
            row += fmt::format(" {:>11.2f}", eigen.updates / eigen.cpu_s / floor);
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
  std::printf("backend: %s, %d cores\n%s\n\n", backend.c_str(), unthrottle::MachineCores(),
              FormatBlasInfo(DescribeBlas()).c_str());
  std::printf(
      "floor: one update's dense-layer multiply-accumulates at the rate of the eigen backend's "
      "products (learner/eigen/gemm.h), one thread, %.1f CPU-s per size\n"
      "%-8s %-9s %12s %12s %12s\n",
      seconds, "size", "arm", "MMAC/update", "GEMM GMAC/s", "updates/s");
  for (const auto& line : floors) std::printf("%s\n", line.c_str());
  std::printf(
      "\nper case, each backend and thread count in %d rounds of %.2f s of wall clock, after %d "
      "warm-up updates, each round after one untimed update; the eigen backend's thread counts "
      "in the same rounds, interleaved (in pairs of rounds, a random order and its reverse), "
      "torch's one after the other (its thread count is the process's): updates/s is the "
      "median round's rate, updates/cpu-s all rounds' updates over their CPU time (the timing "
      "thread's on one thread, the process's on more), ms/update 1000 / updates/s\n",
      rounds, round_s, kWarmupUpdates);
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
  if (backends.back() == "eigen" && has_single && thread_counts.size() > 1) {
    // The floor of T threads is T times the one-thread floor (the GEMM rate measured above,
    // on one core).
    std::printf(
        "\neigen on more threads, wall clock: updates/s and 1 thread are medians of the rounds "
        "above, with their quartiles q1-q3; speed-up is the median (q1-q3) of the per-round "
        "ratios, each round's rate over the one-thread round beside it, so that a neighbour's "
        "load that changes over seconds cancels; floor x T = T times the one-thread floor\n"
        "%-8s %-9s %7s %10s %13s %10s %13s %9s %11s %10s %11s\n",
        "size", "arm", "threads", "updates/s", "q1-q3", "1 thread", "q1-q3", "speed-up", "q1-q3",
        "floor x T", "rate/floor");
    const auto range = [](const Spread& spread, int digits) {
      return fmt::format("{:.{}f}-{:.{}f}", spread.q1, digits, spread.q3, digits);
    };
    for (const Case& entry : cases) {
      const Contender& single = entry.Get("eigen", 1);
      const Spread one = Quartiles(single.round_rates);
      for (int threads : thread_counts) {
        if (threads == 1) continue;
        const Contender& contender = entry.Get("eigen", threads);
        const Spread rate = Quartiles(contender.round_rates);
        const Spread speed_up = Quartiles(RoundRatios(contender, single));
        std::printf("%-8s %-9s %7d %10.1f %13s %10.1f %13s %8.2fx %11s %10.1f %11.2f\n",
                    entry.size->name, entry.arm->name, threads, rate.median, range(rate, 0).c_str(),
                    one.median, range(one, 0).c_str(), speed_up.median, range(speed_up, 2).c_str(),
                    threads * entry.floor, rate.median / (threads * entry.floor));
      }
    }
  }
  return 0;
}
