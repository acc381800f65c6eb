#include "common/seeding.h"

#include <cmath>

namespace unthrottle {
namespace {

uint64_t SplitMix64(uint64_t& state) {
  uint64_t z = (state += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

uint64_t RotateLeft(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

}  // namespace

uint64_t DeriveSeed(uint64_t run_seed, SeedRole role, uint64_t actor_id, uint64_t env_index) {
  uint64_t state = run_seed;
  uint64_t mixed = SplitMix64(state);
  for (uint64_t word : {static_cast<uint64_t>(role), actor_id, env_index}) {
    state = mixed ^ word;
    mixed = SplitMix64(state);
  }
  return mixed;
}

Rng::Rng(uint64_t seed) {
  uint64_t state = seed;
  for (uint64_t& word : s_) word = SplitMix64(state);
}

Rng::Rng(const State& state) : has_spare_(state.has_spare), spare_(state.spare) {
  for (int i = 0; i < 4; ++i) s_[i] = state.words[i];
}

Rng::State Rng::state() const {
  State state;
  for (int i = 0; i < 4; ++i) state.words[i] = s_[i];
  state.has_spare = has_spare_;
  state.spare = spare_;
  return state;
}

uint64_t Rng::NextU64() {
  const uint64_t result = RotateLeft(s_[0] + s_[3], 23) + s_[0];
  const uint64_t t = s_[1] << 17;
  s_[2] ^= s_[0];
  s_[3] ^= s_[1];
  s_[1] ^= s_[2];
  s_[0] ^= s_[3];
  s_[2] ^= t;
  s_[3] = RotateLeft(s_[3], 45);
  return result;
}

double Rng::Uniform() { return static_cast<double>(NextU64() >> 11) * 0x1.0p-53; }

uint64_t Rng::UniformIndex(uint64_t n) {
  unsigned __int128 product = static_cast<unsigned __int128>(NextU64()) * n;
  uint64_t low = static_cast<uint64_t>(product);
  if (low < n) {
    const uint64_t threshold = -n % n;
    while (low < threshold) {
      product = static_cast<unsigned __int128>(NextU64()) * n;
      low = static_cast<uint64_t>(product);
    }
  }
  return static_cast<uint64_t>(product >> 64);
}

double Rng::Normal() {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  double u1 = Uniform();
  while (u1 <= 0.0) u1 = Uniform();
  const double u2 = Uniform();
  const double radius = std::sqrt(-2.0 * std::log(u1));
  const double angle = 2.0 * M_PI * u2;
  spare_ = radius * std::sin(angle);
  has_spare_ = true;
  return radius * std::cos(angle);
}

}  // namespace unthrottle
