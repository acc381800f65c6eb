// The Eigen backend against the LibTorch reference. From the same checkpoint (written by the
// LibTorch backend, loaded into the Eigen one), batch and noise, one update of each gives the
// same parameters, Adam moments, log_alpha and diagnostics, to float32 rounding: in both arms,
// with the mask firing nowhere, somewhere and everywhere, on a subset of dimensions, in every
// entropy mode, at the toy and at the driving size. And 1,000 updates stay close.

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "learner/backend.h"
#include "tests/learner/eigen_test_util.h"
#include "tests/learner/learner_test_util.h"

namespace unthrottle::learner {
namespace {

using testing::LargestError;
using testing::OwnedBatch;
using testing::OwnedNoise;
using testing::RelativeError;
using testing::StateErrors;

constexpr int kBatch = 256;
constexpr double kLearningRate = 3e-4;
// Largest relative error (tests/learner/eigen_test_util.h) after one update of a parameter
// tensor or log_alpha, and of an Adam moment: moments hold gradients and squared gradients,
// sums that may cancel far below the size of their terms, which sets their rounding.
constexpr double kParameterTolerance = 1e-5;
constexpr double kMomentTolerance = 1e-4;

bool IsMoment(const std::string& name) { return name.find("_optimizer.") != std::string::npos; }
bool IsTrainedParameter(const std::string& name) {
  return !IsMoment(name) && (name.rfind("actor.", 0) == 0 || name.rfind("critic1.", 0) == 0 ||
                             name.rfind("critic2.", 0) == 0);
}

const ckpt::AdamSlot& FindSlot(const ckpt::Checkpoint& checkpoint, const std::string& name) {
  for (const auto* optimizer : {&checkpoint.actor_optimizer(), &checkpoint.critic_optimizer()})
    for (const auto& slot : optimizer->slots())
      if (slot.name() == name) return slot;
  ADD_FAILURE() << "no optimiser slot " << name;
  static const ckpt::AdamSlot kEmpty;
  return kEmpty;
}

// From a fresh optimiser the compared step is Adam's first, p -= lr f(g) with
// f(g) = g / (|g| + eps), eps = 1e-8: about lr sign(g) for most entries, but with slope up to
// 1 / eps where |g| is near eps, and a gradient that cancels to that size carries rounding of
// its own size. So each entry may differ by what its gradient difference explains,
// lr |dg| sup f' over [g_torch, g_eigen] (the gradients are 10 m, m the first moments, which
// are compared on their own), plus the parameter tolerance. Writes the largest relative
// parameter error over the entries whose gradient is clear of eps (|g| > 1e-6) to `clear`.
void ExpectFirstStepParity(const ckpt::Checkpoint& want, const ckpt::Checkpoint& got,
                           const std::string& name, double* clear) {
  constexpr double kAdamEps = 1e-8;
  const msg::Tensor& expected = testing::FindTensor(want, name);
  const msg::Tensor& actual = testing::FindTensor(got, name);
  const msg::Tensor& expected_moment = FindSlot(want, name).exp_avg();
  const msg::Tensor& actual_moment = FindSlot(got, name).exp_avg();
  ASSERT_EQ(actual.data_size(), expected.data_size());
  ASSERT_EQ(expected_moment.data_size(), expected.data_size());
  ASSERT_EQ(actual_moment.data_size(), expected.data_size());
  double scale = 1e-8;
  for (float value : expected.data()) scale = std::max(scale, std::abs(double(value)));
  for (int i = 0; i < expected.data_size(); ++i) {
    const double g_expected = expected_moment.data(i) / 0.1, g_actual = actual_moment.data(i) / 0.1;
    const double nearest =
        g_expected * g_actual <= 0 ? 0.0 : std::min(std::abs(g_expected), std::abs(g_actual));
    const double slope = kAdamEps / ((nearest + kAdamEps) * (nearest + kAdamEps));
    const double explained = kLearningRate * std::abs(g_actual - g_expected) * slope;
    const double difference = std::abs(double(actual.data(i)) - expected.data(i));
    EXPECT_LE(difference, explained + kParameterTolerance * scale)
        << name << "[" << i << "]: gradients " << g_expected << " and " << g_actual;
    if (nearest > 1e-6) *clear = std::max(*clear, difference / scale);
  }
}

struct Size {
  const char* name;
  int obs_dim, act_dim;
  std::vector<int> hidden;
};
const Size kToy{"Toy", 2, 1, {64, 64}};
const Size kDriving{"Driving", 259, 2, {256, 256}};

// Where the bypass mask fires in the update that is compared.
enum class Firing { kOff, kNowhere, kSomewhere, kEverywhere };

struct Arm {
  const char* name;
  bool bypass_off;
  double a_on, delta;
  std::vector<int> bypass_dims;
  double blame_probability;
  Firing firing;
  // Scales the mu head of the compared checkpoint: a freshly initialised actor's mean is far
  // from the gated band [0.9, 0.999], a scaled one reaches it for some rows.
  double mu_gain = 1;
};

struct Case {
  std::string name;
  Size size;
  Arm arm;
  config::EntropyMode entropy;
  // LibTorch updates before the checkpoint (0: the compared update is Adam's first step).
  int warm_up;
};

void PrintTo(const Case& c, std::ostream* out) { *out << c.name; }

// Small observations keep |tanh(mu)| far below any band.
double ObsScale(const Arm& arm) { return arm.firing == Firing::kNowhere ? 0.05 : 1.0; }

config::SacConfig MakeConfig(const Case& c, const std::string& backend) {
  config::SacConfig sac = testing::Sac(c.size.hidden, c.arm.bypass_off);
  sac.set_backend(backend);
  sac.set_entropy(c.entropy);
  sac.set_a_on(c.arm.a_on);
  sac.set_delta(c.arm.delta);
  for (int d : c.arm.bypass_dims) sac.add_bypass_dims(d);
  if (c.entropy == config::ENTROPY_FROZEN) sac.set_initial_log_alpha(-0.7);
  return sac;
}

void ExpectSameDiagnostics(const UpdateDiagnostics& expected, const UpdateDiagnostics& actual) {
  EXPECT_EQ(actual.alpha, expected.alpha);
  EXPECT_LE(RelativeError(expected.actor_loss, actual.actor_loss), 1e-5) << actual.actor_loss;
  EXPECT_LE(RelativeError(expected.critic_loss, actual.critic_loss), 1e-5) << actual.critic_loss;
  EXPECT_LE(RelativeError(expected.alpha_loss, actual.alpha_loss), 1e-5) << actual.alpha_loss;
  EXPECT_EQ(actual.bypass, expected.bypass);
  EXPECT_LE(RelativeError(expected.bypass_grad_ratio, actual.bypass_grad_ratio), 1e-4)
      << actual.bypass_grad_ratio << " vs " << expected.bypass_grad_ratio;
  ASSERT_EQ(actual.dims.size(), expected.dims.size());
  for (size_t d = 0; d < expected.dims.size(); ++d) {
    const DimDiagnostics& want = expected.dims[d];
    const DimDiagnostics& got = actual.dims[d];
    EXPECT_EQ(got.sat_frac, want.sat_frac) << d;
    EXPECT_EQ(got.mask_frac, want.mask_frac) << d;
    EXPECT_EQ(got.masked, want.masked) << d;
    EXPECT_LE(RelativeError(want.w_mean, got.w_mean), 1e-4) << d << ": " << got.w_mean;
    EXPECT_LE(RelativeError(want.w_abs, got.w_abs), 1e-4) << d << ": " << got.w_abs;
    EXPECT_EQ(got.into_wall_frac, want.into_wall_frac) << d;
  }
}

class EigenParityTest : public ::testing::TestWithParam<Case> {};

TEST_P(EigenParityTest, OneUpdateFromTheSameCheckpointMatchesTorch) {
  const Case& c = GetParam();
  const Size& size = c.size;
  auto torch = MakeLearnerBackend(size.obs_dim, size.act_dim, MakeConfig(c, "torch"), 41);
  auto eigen = MakeLearnerBackend(size.obs_dim, size.act_dim, MakeConfig(c, "eigen"), 42);
  const double obs_scale = ObsScale(c.arm);
  Rng rng(43);
  for (int i = 0; i < c.warm_up; ++i) {
    const OwnedBatch batch = testing::RandomBatch(rng, kBatch, size.obs_dim, size.act_dim,
                                                  obs_scale, c.arm.blame_probability);
    torch->Update(batch.view());
  }
  ckpt::Checkpoint start = torch->SaveCheckpoint();
  for (auto& tensor : *start.mutable_parameters())
    if (tensor.name().rfind("actor.mu.", 0) == 0)
      for (float& value : *tensor.mutable_data()) value *= static_cast<float>(c.arm.mu_gain);
  torch->LoadCheckpoint(start);
  eigen->LoadCheckpoint(start);

  const OwnedBatch batch = testing::RandomBatch(rng, kBatch, size.obs_dim, size.act_dim, obs_scale,
                                                c.arm.blame_probability);
  const OwnedNoise noise = testing::RandomNoise(rng, kBatch, size.act_dim);
  const UpdateDiagnostics expected = torch->Update(batch.view(), noise.view());
  const UpdateDiagnostics actual = eigen->Update(batch.view(), noise.view());

  int64_t masked = 0, eligible = 0;
  for (int d = 0; d < size.act_dim; ++d) {
    const bool in_dims =
        c.arm.bypass_dims.empty() ||
        std::find(c.arm.bypass_dims.begin(), c.arm.bypass_dims.end(), d) != c.arm.bypass_dims.end();
    masked += expected.dims[d].masked;
    eligible += in_dims ? kBatch : 0;
  }
  switch (c.arm.firing) {
    case Firing::kOff:
    case Firing::kNowhere:
      EXPECT_EQ(masked, 0);
      break;
    case Firing::kSomewhere:
      EXPECT_GT(masked, 0);
      EXPECT_LT(masked, eligible);
      break;
    case Firing::kEverywhere:
      EXPECT_EQ(masked, eligible);
      break;
  }
  ExpectSameDiagnostics(expected, actual);

  const ckpt::Checkpoint want = torch->SaveCheckpoint(), got = eigen->SaveCheckpoint();
  double parameter_error = 0, moment_error = 0;
  for (const testing::TensorError& error : StateErrors(want, got)) {
    if (c.warm_up == 0 && IsTrainedParameter(error.name)) {
      ExpectFirstStepParity(want, got, error.name, &parameter_error);
    } else if (IsMoment(error.name)) {
      EXPECT_LE(error.relative, kMomentTolerance) << error.name;
      moment_error = std::max(moment_error, error.relative);
    } else {
      EXPECT_LE(error.relative, kParameterTolerance) << error.name;
      parameter_error = std::max(parameter_error, error.relative);
    }
  }
  std::printf("[ parity ] %-48s largest relative error: parameters %.1e, moments %.1e\n",
              c.name.c_str(), parameter_error, moment_error);
}

std::vector<Case> OneUpdateCases() {
  const std::vector<Arm> arms = {
      {"Baseline", true, 0.9, 0.001, {}, 1.0, Firing::kOff},
      {"GatedNowhere", false, 0.9, 0.001, {}, 1.0, Firing::kNowhere},
      {"GatedSomewhere", false, 0.9, 0.001, {}, 1.0, Firing::kSomewhere, /*mu_gain=*/8},
      {"UngatedEverywhere", false, 0.0, 0.0, {}, 1.0, Firing::kEverywhere},
      {"UngatedHalfBlamed", false, 0.0, 0.0, {}, 0.5, Firing::kSomewhere},
      {"UngatedSecondDim", false, 0.0, 0.0, {1}, 1.0, Firing::kEverywhere},
  };
  const std::pair<const char*, config::EntropyMode> entropies[] = {
      {"Auto", config::ENTROPY_AUTO},
      {"Off", config::ENTROPY_OFF},
      {"Frozen", config::ENTROPY_FROZEN}};
  std::vector<Case> cases;
  for (const Size& size : {kToy, kDriving}) {
    for (const Arm& arm : arms) {
      if (!arm.bypass_dims.empty() && size.act_dim < 2) continue;
      for (const auto& [entropy_name, entropy] : entropies) {
        for (int warm_up : {0, 2}) {
          cases.push_back({std::string(size.name) + arm.name + entropy_name +
                               (warm_up > 0 ? "AfterWarmUp" : "FromInitialisation"),
                           size, arm, entropy, warm_up});
        }
      }
    }
  }
  return cases;
}

INSTANTIATE_TEST_SUITE_P(Cases, EigenParityTest, ::testing::ValuesIn(OneUpdateCases()),
                         [](const ::testing::TestParamInfo<Case>& info) {
                           return info.param.name;
                         });

// 1,000 updates on fixed streams of batches and noise. Free-running float32 training is
// chaotic here, whatever computes it: a ReLU pre-activation within rounding of zero passes its
// gradient in one run and not in the other, a dead unit revives in one run only, and from
// then on the runs part. LibTorch against itself, with one weight moved by one ulp, parts as
// far as it does against this backend: by 4e-3 .. 4e-1 of the largest weight of a tensor
// within 1,000 updates (5e-4 .. 6e-2 in norm), on this stream and on others. So the Eigen backend
// shadows LibTorch's trajectory: at each of its 1,000 states (Adam's step counts and moments,
// log_alpha, the targets as training leaves them), loaded with LibTorch's state, it must make
// LibTorch's update.
class EigenLongRunParityTest : public ::testing::TestWithParam<Arm> {};

TEST_P(EigenLongRunParityTest, MakesTorchsUpdateAtEveryStateOf1000Updates) {
  constexpr int kUpdates = 1000, kRows = 64;
  const Arm& arm = GetParam();
  const Case c{arm.name, kToy, arm, config::ENTROPY_AUTO, 0};
  auto torch = MakeLearnerBackend(kToy.obs_dim, kToy.act_dim, MakeConfig(c, "torch"), 51);
  auto eigen = MakeLearnerBackend(kToy.obs_dim, kToy.act_dim, MakeConfig(c, "eigen"), 52);
  const ckpt::Checkpoint initial = torch->SaveCheckpoint();
  ckpt::Checkpoint state = initial;
  Rng rng(53);
  double largest = 0, largest_loss = 0;
  int worst_update = -1;
  for (int update = 0; update < kUpdates; ++update) {
    const OwnedBatch batch =
        testing::RandomBatch(rng, kRows, kToy.obs_dim, kToy.act_dim, /*obs_scale=*/2.0);
    const OwnedNoise noise = testing::RandomNoise(rng, kRows, kToy.act_dim);
    eigen->LoadCheckpoint(state);
    const UpdateDiagnostics expected = torch->Update(batch.view(), noise.view());
    const UpdateDiagnostics actual = eigen->Update(batch.view(), noise.view());
    largest_loss = std::max({largest_loss, RelativeError(expected.critic_loss, actual.critic_loss),
                             RelativeError(expected.actor_loss, actual.actor_loss)});
    state = torch->SaveCheckpoint();
    const testing::TensorError error =
        LargestError(testing::ParameterErrors(state, eigen->SaveCheckpoint()));
    if (error.relative > largest) {
      largest = error.relative;
      worst_update = update;
    }
    ASSERT_LE(error.relative, kParameterTolerance) << "update " << update << ": " << error.name;
  }
  EXPECT_LE(largest_loss, 1e-5);
  // The states must be far from the start for this to test more than the first updates.
  const testing::TensorError moved = LargestError(testing::ParameterErrors(initial, state));
  EXPECT_GT(moved.relative, 0.1);
  std::printf(
      "[ parity ] %d shadowed updates, %-10s largest relative error: parameters %.1e "
      "(update %d), losses %.1e\n",
      kUpdates, arm.name, largest, worst_update, largest_loss);
}

INSTANTIATE_TEST_SUITE_P(
    Arms, EigenLongRunParityTest,
    ::testing::Values(Arm{"Baseline", true, 0.9, 0.001, {}, 1.0, Firing::kOff},
                      Arm{"Ungated", false, 0.0, 0.0, {}, 1.0, Firing::kEverywhere}),
    [](const ::testing::TestParamInfo<Arm>& info) { return std::string(info.param.name); });

}  // namespace
}  // namespace unthrottle::learner
