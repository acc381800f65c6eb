#pragma once
// Deterministic mutations of fuzz inputs, so that the corpus replay test exercises the targets
// beyond their seeds in every build, without libFuzzer: bit flips, interesting integers and
// floats (0, -1, INT_MAX, NaN, inf, ...) written over the bytes, inserted, erased and repeated
// ranges, truncation and splices with another input. A fixed seed gives the same inputs on
// every machine (common/seeding.h's Rng).

#include <cstdint>
#include <string>
#include <vector>

#include "common/seeding.h"

namespace unthrottle::fuzz {

class Mutator {
 public:
  explicit Mutator(uint64_t seed) : rng_(seed) {}

  // `input` changed by one to four mutations; `others` (may be empty) are splice partners.
  std::string Mutate(const std::string& input, const std::vector<std::string>& others);

 private:
  void MutateOnce(std::string& bytes, const std::vector<std::string>& others);
  size_t Below(size_t n) { return n == 0 ? 0 : static_cast<size_t>(rng_.UniformIndex(n)); }

  Rng rng_;
};

}  // namespace unthrottle::fuzz
