// The Eigen backend on several threads computes bit for bit what it computes on one: its
// products split over a pool (gemm.h) and whole updates, for every arm and entropy mode at
// the toy and the driving size; its pool is started once; and how many threads a run's
// learner gets by default.

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <atomic>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "common/run_config.h"
#include "learner/eigen/eigen_backend.h"
#include "learner/eigen/gemm.h"
#include "learner/eigen/sac_step.h"
#include "learner/eigen/worker_pool.h"
#include "tests/learner/learner_test_util.h"

namespace unthrottle::learner {
namespace {

using RowMajor = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

template <class A, class B>
bool SameBits(const A& a, const B& b) {
  if (a.rows() != b.rows() || a.cols() != b.cols()) return false;
  for (Eigen::Index j = 0; j < a.cols(); ++j)
    for (Eigen::Index i = 0; i < a.rows(); ++i)
      if (std::memcmp(&a.coeffRef(i, j), &b.coeffRef(i, j), sizeof(float)) != 0) return false;
  return true;
}

TEST(WorkerPoolTest, RunsEveryChunkOnceAndRethrowsAChunksError) {
  eigen::WorkerPool pool(3);
  for (int region = 0; region < 500; ++region) {
    const int chunks = 1 + region % 7;
    std::vector<std::atomic<int>> calls(static_cast<size_t>(chunks));
    std::atomic<bool> bad_thread{false};
    pool.Run(chunks, [&](int chunk, int thread) {
      ++calls[static_cast<size_t>(chunk)];
      if (thread < 0 || thread >= 3) bad_thread = true;
    });
    for (auto& count : calls) ASSERT_EQ(count.load(), 1) << "region " << region;
    ASSERT_FALSE(bad_thread);
  }
  EXPECT_THROW(pool.Run(3,
                        [](int chunk, int) {
                          if (chunk == 2) throw std::runtime_error("chunk failed");
                        }),
               std::runtime_error);
  std::atomic<int> after{0};
  pool.Run(3, [&](int, int) { ++after; });
  EXPECT_EQ(after.load(), 3);
  EXPECT_THROW(pool.Run(0, [](int, int) {}), std::invalid_argument);
  EXPECT_THROW(eigen::WorkerPool(0), std::invalid_argument);
}

// A region does not wait for a worker to take its share: while the worker is held inside the
// first chunk it claimed, the caller runs every other chunk (else this would time out).
TEST(WorkerPoolTest, TheCallerRunsTheChunksAHeldWorkerDoesNotClaim) {
  eigen::WorkerPool pool(2);
  constexpr int kChunks = 8;
  for (int region = 0; region < 50; ++region) {
    std::atomic<int> by_caller{0};
    std::atomic<bool> worker_held{false}, caller_did_the_rest{false};
    pool.Run(kChunks, [&](int, int thread) {
      if (thread == 0) {
        ++by_caller;
        return;
      }
      if (worker_held.exchange(true)) return;
      const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(10);
      while (by_caller.load() < kChunks - 1 && std::chrono::steady_clock::now() < give_up)
        std::this_thread::yield();
      caller_did_the_rest = by_caller.load() == kChunks - 1;
    });
    if (worker_held) ASSERT_TRUE(caller_did_the_rest) << "region " << region;
  }
}

TEST(SplitRangeTest, CoversTheRangeInOrderAtMultiplesOfTheGranule) {
  for (long count : {0L, 1L, 7L, 259L, 512L}) {
    for (int parts = 1; parts <= 4; ++parts) {
      long next = 0;
      for (int part = 0; part < parts; ++part) {
        const eigen::IndexRange range = eigen::SplitRange(count, 4, parts, part);
        EXPECT_EQ(range.begin, next);
        EXPECT_LE(range.begin, range.end);
        if (range.end != count) EXPECT_EQ(range.end % 4, 0);
        next = range.end;
      }
      EXPECT_EQ(next, count) << count << " in " << parts;
    }
  }
}

TEST(ThreadsPayTest, ForTheDrivingNetworksNotForTheToys) {
  const auto networks = [](int obs_dim, int act_dim, int width) {
    config::SacConfig sac = testing::Sac({width, width});
    return eigen::MakeSacNetworks(ResolveSacParams(obs_dim, act_dim, sac));
  };
  EXPECT_FALSE(eigen::ThreadsPay(networks(2, 1, 64), 256));
  EXPECT_TRUE(eigen::ThreadsPay(networks(259, 2, 128), 256));
  EXPECT_TRUE(eigen::ThreadsPay(networks(259, 2, 256), 256));
  EXPECT_FALSE(eigen::ThreadsPay(networks(259, 2, 256), 16));
}

struct Shape {
  int m, n, k;
};

class ThreadedGemmTest : public ::testing::TestWithParam<Shape> {};

// Every storage order of the operands and of the result, plain and accumulating.
TEST_P(ThreadedGemmTest, EqualsOneThreadBitForBit) {
  const auto [m, n, k] = GetParam();
  const Eigen::MatrixXf a = Eigen::MatrixXf::Random(m, k), b = Eigen::MatrixXf::Random(k, n);
  const RowMajor a_rows = a, b_rows = b;
  const Eigen::MatrixXf start = Eigen::MatrixXf::Random(m, n);
  const Eigen::Index floats = static_cast<Eigen::Index>(std::max({m, n, k})) * std::max({m, n, k});

  eigen::GemmWorkspace single;
  single.Reserve(floats);
  for (int threads : {2, 3}) {
    eigen::WorkerPool pool(threads);
    eigen::GemmWorkspace split;
    split.SetPool(&pool);
    split.Reserve(floats);
    for (int order = 0; order < 4; ++order) {
      for (bool accumulate : {false, true}) {
        Eigen::MatrixXf expected = start, actual = start;
        RowMajor expected_rows = start, actual_rows = start;
        const auto run = [&](eigen::GemmWorkspace& workspace, Eigen::MatrixXf& c,
                             RowMajor& c_rows) {
          switch (order) {
            case 0:
              return eigen::Gemm(a, b, c, accumulate, workspace);
            case 1:
              return eigen::Gemm(a_rows, b, c, accumulate, workspace);
            case 2:
              return eigen::Gemm(a, b_rows, c_rows, accumulate, workspace);
            default:
              return eigen::Gemm(a_rows, b_rows, c_rows, accumulate, workspace);
          }
        };
        run(single, expected, expected_rows);
        run(split, actual, actual_rows);
        EXPECT_TRUE(SameBits(expected, actual) && SameBits(expected_rows, actual_rows))
            << m << "x" << n << "x" << k << " order " << order << " accumulate " << accumulate
            << " threads " << threads;
      }
    }
  }
}

// The driving network's products (obs 259 + action 2, [256, 256], batch 256, both critics'
// first layers stacked), odd shapes whose column count is no multiple of 4, and the toy
// network's 64-row products, split as the driving ones are when a pool is given.
INSTANTIATE_TEST_SUITE_P(Shapes, ThreadedGemmTest,
                         ::testing::Values(Shape{256, 512, 259}, Shape{512, 512, 259},
                                           Shape{259, 256, 256}, Shape{256, 259, 256},
                                           Shape{512, 512, 256}, Shape{257, 263, 261},
                                           Shape{100, 1001, 77}, Shape{600, 37, 600},
                                           // 64 rows, gemm64's kernel (the toy networks).
                                           Shape{64, 512, 64}, Shape{64, 512, 3},
                                           Shape{64, 1030, 66}));

struct UpdateCase {
  std::string name;
  int obs_dim, act_dim;
  std::vector<int> hidden;
  bool bypass_off;
  double a_on, delta;
  config::EntropyMode entropy;
};

std::string CaseName(const ::testing::TestParamInfo<UpdateCase>& info) { return info.param.name; }

// Every arm (baseline, gated, ungated) and entropy mode (auto, off, frozen) at the toy size
// (obs 2, act 1, [64, 64]) and the driving size (obs 259, act 2, [256, 256]).
std::vector<UpdateCase> EveryArmAndEntropyMode() {
  struct Size {
    const char* name;
    int obs_dim, act_dim, width;
  };
  struct Arm {
    const char* name;
    bool bypass_off;
    double a_on, delta;
  };
  struct Entropy {
    const char* name;
    config::EntropyMode mode;
  };
  std::vector<UpdateCase> cases;
  for (const Size& size : {Size{"Toy", 2, 1, 64}, Size{"Drive", 259, 2, 256}})
    for (const Arm& arm : {Arm{"Baseline", true, 0.9, 0.001}, Arm{"Gated", false, 0.9, 0.001},
                           Arm{"Ungated", false, 0, 0}})
      for (const Entropy& entropy :
           {Entropy{"Auto", config::ENTROPY_AUTO}, Entropy{"Off", config::ENTROPY_OFF},
            Entropy{"Frozen", config::ENTROPY_FROZEN}})
        cases.push_back({std::string(size.name) + arm.name + entropy.name, size.obs_dim,
                         size.act_dim, std::vector<int>{size.width, size.width}, arm.bypass_off,
                         arm.a_on, arm.delta, entropy.mode});
  return cases;
}

class ThreadedUpdateTest : public ::testing::TestWithParam<UpdateCase> {};

std::vector<double> Flatten(const UpdateDiagnostics& report) {
  std::vector<double> values = {report.alpha,      report.actor_loss,     report.critic_loss,
                                report.alpha_loss, double(report.bypass), report.bypass_grad_ratio};
  for (const DimDiagnostics& dim : report.dims) {
    values.insert(values.end(), {dim.sat_frac, dim.mask_frac, double(dim.masked), dim.w_mean,
                                 dim.w_abs, dim.into_wall_frac});
  }
  return values;
}

// Three updates from one initial state on the same batches (the later ones saturate the
// policy so that the gated mask fires): parameters, optimiser state, generator and every
// diagnostic are the same bits with 1, 2 and 3 threads.
TEST_P(ThreadedUpdateTest, AnyThreadCountGivesTheSameBits) {
  const UpdateCase& c = GetParam();
  config::SacConfig sac = testing::Sac(c.hidden, c.bypass_off);
  sac.set_a_on(c.a_on);
  sac.set_delta(c.delta);
  sac.set_entropy(c.entropy);
  Rng rng(5);
  constexpr int kBatch = 256;
  std::vector<testing::OwnedBatch> batches;
  batches.push_back(testing::RandomBatch(rng, kBatch, c.obs_dim, c.act_dim, /*obs_scale=*/1));
  for (int i = 0; i < 2; ++i)
    batches.push_back(testing::RandomBatch(rng, kBatch, c.obs_dim, c.act_dim, /*obs_scale=*/30));

  ckpt::Checkpoint reference;
  std::vector<std::vector<double>> reference_reports;
  int64_t masked = 0;
  for (int threads : {1, 2, 3}) {
    sac.set_num_threads(threads);
    auto learner = MakeEigenBackend(ResolveSacParams(c.obs_dim, c.act_dim, sac), /*run_seed=*/7);
    std::vector<std::vector<double>> reports;
    for (const testing::OwnedBatch& batch : batches) {
      const UpdateDiagnostics report = learner->Update(batch.view());
      if (threads == 1)
        for (const DimDiagnostics& dim : report.dims) masked += dim.masked;
      reports.push_back(Flatten(report));
    }
    const ckpt::Checkpoint state = learner->SaveCheckpoint();
    if (threads == 1) {
      reference = state;
      reference_reports = reports;
      continue;
    }
    std::string difference;
    EXPECT_TRUE(testing::SameCheckpoint(reference, state, &difference))
        << threads << " threads: " << difference;
    // Bits, not values: a zero of the other sign compares equal.
    EXPECT_EQ(reference.SerializeAsString(), state.SerializeAsString()) << threads << " threads";
    for (size_t u = 0; u < reports.size(); ++u)
      for (size_t i = 0; i < reports[u].size(); ++i)
        EXPECT_EQ(std::memcmp(&reports[u][i], &reference_reports[u][i], sizeof(double)), 0)
            << threads << " threads, update " << u << ", diagnostic " << i;
  }
  if (!c.bypass_off) EXPECT_GT(masked, 0) << "the bypass never fired, so it was not compared";
}

INSTANTIATE_TEST_SUITE_P(ArmsAndSizes, ThreadedUpdateTest,
                         ::testing::ValuesIn(EveryArmAndEntropyMode()), CaseName);

// The toy networks stay on one thread (ThreadsPay), so the test above runs them unthreaded.
// Forced onto a pool, their 64-row products split and their critics run one per thread, and
// a step still computes the same bits: the per-shape choice is one of speed only.
TEST(ThreadedSacStepTest, ToyNetworksForcedOntoThreadsGiveTheSameBits) {
  constexpr int kObs = 2, kAct = 1, kBatch = 256;
  config::SacConfig sac = testing::Sac({64, 64}, /*bypass_off=*/false);
  sac.set_a_on(0);
  sac.set_delta(0);
  const SacParams params = ResolveSacParams(kObs, kAct, sac);
  eigen::SacNetworks start = eigen::MakeSacNetworks(params);
  ASSERT_FALSE(eigen::ThreadsPay(start, kBatch));
  start.actor.setRandom();
  start.critics.setRandom();
  start.targets = start.critics;
  Rng rng(11);
  std::vector<testing::OwnedBatch> batches;
  std::vector<testing::OwnedNoise> noises;
  for (int i = 0; i < 3; ++i) {
    batches.push_back(testing::RandomBatch(rng, kBatch, kObs, kAct));
    noises.push_back(testing::RandomNoise(rng, kBatch, kAct));
  }

  const auto run = [&](eigen::WorkerPool* pool, std::vector<std::vector<double>>& reports) {
    eigen::SacNetworks net = start;
    eigen::SacWorkspace workspace;
    workspace.pool = pool;
    eigen::PrepareWorkspace(net, kBatch, workspace);
    if (pool != nullptr) workspace.gemm.SetPool(pool);  // what ThreadsPay declined
    for (size_t i = 0; i < batches.size(); ++i)
      reports.push_back(Flatten(eigen::SacStep(net, params, batches[i].view(), noises[i].obs.data(),
                                               noises[i].next_obs.data(), workspace)));
    return net;
  };
  std::vector<std::vector<double>> reference_reports;
  const eigen::SacNetworks reference = run(nullptr, reference_reports);
  for (int threads : {2, 3}) {
    eigen::WorkerPool pool(threads);
    std::vector<std::vector<double>> reports;
    const eigen::SacNetworks net = run(&pool, reports);
    EXPECT_TRUE(SameBits(reference.actor, net.actor)) << threads << " threads";
    EXPECT_TRUE(SameBits(reference.critics, net.critics)) << threads << " threads";
    EXPECT_TRUE(SameBits(reference.targets, net.targets)) << threads << " threads";
    for (const auto& [a, b] : {std::pair(&reference.actor_adam, &net.actor_adam),
                               std::pair(&reference.critic_adam, &net.critic_adam),
                               std::pair(&reference.alpha_adam, &net.alpha_adam)}) {
      EXPECT_TRUE(SameBits(a->exp_avg, b->exp_avg)) << threads << " threads";
      EXPECT_TRUE(SameBits(a->exp_avg_sq, b->exp_avg_sq)) << threads << " threads";
      EXPECT_EQ(a->steps, b->steps);
    }
    EXPECT_EQ(std::memcmp(&reference.log_alpha, &net.log_alpha, sizeof(float)), 0);
    EXPECT_EQ(reports.size(), reference_reports.size());
    for (size_t u = 0; u < reports.size(); ++u)
      EXPECT_EQ(std::memcmp(reports[u].data(), reference_reports[u].data(),
                            reports[u].size() * sizeof(double)),
                0)
          << threads << " threads, update " << u;
  }
}

int ProcessThreads() {
  int threads = 0;
  for (const auto& entry : std::filesystem::directory_iterator("/proc/self/task")) {
    (void)entry;
    ++threads;
  }
  return threads;
}

// The backend's pool is its own and persistent: sac.num_threads = 3 starts two threads with
// the backend, none per update (updates of networks large enough to use them), and ends them
// with it.
TEST(ThreadedBackendTest, StartsItsThreadsOnceAndNonePerUpdate) {
  constexpr int kObs = 259, kAct = 2, kBatch = 256;
  const int before = ProcessThreads();
  config::SacConfig sac = testing::Sac({128, 128});
  sac.set_num_threads(3);
  {
    auto learner = MakeEigenBackend(ResolveSacParams(kObs, kAct, sac), /*run_seed=*/3);
    EXPECT_EQ(ProcessThreads(), before + 2);
    Rng rng(4);
    const testing::OwnedBatch batch = testing::RandomBatch(rng, kBatch, kObs, kAct);
    for (int i = 0; i < 3; ++i) learner->Update(batch.view());
    EXPECT_EQ(ProcessThreads(), before + 2);
  }
  EXPECT_EQ(ProcessThreads(), before);
}

// sac.num_threads = 0 (auto, the default): a lone run's eigen learner gets the machine's
// cores, each of J runs at a time floor(cores / J) and at least one; a value that is set is
// kept; the torch backend and serial mode get one. The returned line is run_info.txt's.
TEST(LearnerThreadsTest, AutoGivesALoneRunTheCoresAndEachOfJRunsTheirShare) {
  const int cores = MachineCores();
  const auto resolve = [](config::RunConfig config, int parallel_runs) {
    const std::string said = ResolveLearnerThreads(config, parallel_runs);
    return std::pair(config.sac().num_threads(), said);
  };
  config::RunConfig config;
  ASSERT_EQ(config.sac().num_threads(), 0);
  ASSERT_EQ(config.sac().backend(), "eigen");
  EXPECT_EQ(resolve(config, 1),
            std::pair(cores, std::to_string(cores) + " (auto: " + std::to_string(cores) +
                                 " cores, 1 run at a time)"));
  for (int jobs : {2, 3, cores, 2 * cores + 1}) {
    const int share = std::max(1, cores / jobs);
    EXPECT_EQ(resolve(config, jobs),
              std::pair(share, std::to_string(share) + " (auto: " + std::to_string(cores) +
                                   " cores, " + std::to_string(jobs) + " runs at a time)"))
        << jobs << " jobs";
  }
  config::RunConfig set = config;
  set.mutable_sac()->set_num_threads(3);
  EXPECT_EQ(resolve(set, 2), std::pair(3, std::string("3 (sac.num_threads)")));
  config::RunConfig torch = config;
  torch.mutable_sac()->set_backend("torch");
  EXPECT_EQ(resolve(torch, 1).first, 1);
  config::RunConfig serial = config;
  serial.set_mode("serial");
  EXPECT_EQ(resolve(serial, 1).first, 1);
}

}  // namespace
}  // namespace unthrottle::learner
