// A PolicyWeights payload as an actor receives it: parsed like Subscriber<Msg> does, then
// loaded into an EigenPolicy that already holds weights (ActorService::HandleWeights) and into
// a fresh one. Weights are refused only with std::invalid_argument, and a refused load leaves
// the old policy computing exactly what it computed before. Accepted weights give a policy of
// the message's spaces and version whose log_std stays within [-20, 2].

#include <cstring>
#include <stdexcept>
#include <vector>

#include "actors/policy/eigen_policy.h"
#include "tests/fuzz/fuzz_target.h"
#include "tests/fuzz/policy_fixture.h"

namespace unthrottle::fuzz {
namespace {

constexpr int kRows = 3;

struct Output {
  std::vector<float> mu, log_std;
};

Output Run(actors::EigenPolicy& policy) {
  std::vector<float> obs(static_cast<size_t>(kRows) * policy.obs_dim());
  for (size_t i = 0; i < obs.size(); ++i) obs[i] = 0.5f * static_cast<float>(i % 5) - 1.0f;
  Output out{std::vector<float>(static_cast<size_t>(kRows) * policy.act_dim()),
             std::vector<float>(static_cast<size_t>(kRows) * policy.act_dim())};
  policy.Forward(obs.data(), kRows, out.mu.data(), out.log_std.data());
  return out;
}

bool SameBits(const std::vector<float>& a, const std::vector<float>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

}  // namespace

Outcome FuzzPolicyWeights(const uint8_t* data, size_t size) {
  msg::PolicyWeights weights;
  if (size > INT32_MAX || !weights.ParseFromArray(data, static_cast<int>(size)))
    return Outcome::kRejected;

  actors::EigenPolicy held(ToyPolicyWeights(/*version=*/7));
  const Output before = Run(held);
  bool loaded = true;
  try {
    held.Load(weights);
  } catch (const std::invalid_argument&) {
    loaded = false;
  }
  if (!loaded) {
    FUZZ_CHECK(
        held.version() == 7 && held.obs_dim() == kPolicyObsDim && held.act_dim() == kPolicyActDim,
        "a refused load changed the policy's version or spaces");
    const Output after = Run(held);
    FUZZ_CHECK(SameBits(before.mu, after.mu) && SameBits(before.log_std, after.log_std),
               "a refused load changed what the policy computes");
    bool constructed = true;
    try {
      actors::EigenPolicy fresh(weights);
    } catch (const std::invalid_argument&) {
      constructed = false;
    }
    FUZZ_CHECK(!constructed, "weights refused by Load are accepted by the constructor");
    return Outcome::kRejected;
  }
  FUZZ_CHECK(held.version() == weights.version(), "loaded version differs from the message's");
  FUZZ_CHECK(held.obs_dim() == static_cast<int>(weights.obs_dim()) &&
                 held.act_dim() == static_cast<int>(weights.act_dim()),
             "loaded spaces differ from the message's");
  const Output out = Run(held);
  for (float value : out.log_std)
    FUZZ_CHECK(
        !(value < actors::EigenPolicy::kLogStdMin || value > actors::EigenPolicy::kLogStdMax),
        "log_std " + std::to_string(value) + " outside [-20, 2]");
  actors::EigenPolicy fresh(weights);
  const Output again = Run(fresh);
  FUZZ_CHECK(SameBits(out.mu, again.mu) && SameBits(out.log_std, again.log_std),
             "the same weights loaded into a used and a fresh policy compute differently");
  return Outcome::kAccepted;
}

}  // namespace unthrottle::fuzz
