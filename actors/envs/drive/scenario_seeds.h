#pragma once
// Every random choice of a scenario (map, destination, traffic, ego parameters) comes from the
// scenario seed, each purpose from its own stream, so a scenario is the same whatever else
// changes (MetaDrive reseeds its engine with the scenario seed; random_traffic = False).

#include <cstdint>

#include "common/seeding.h"

namespace unthrottle::drive {

enum class SeedStream : uint64_t {
  kMap = 1,
  kDestination = 2,
  kTraffic = 3,
  kEgo = 4,
};

inline uint64_t ScenarioStream(uint64_t scenario_seed, SeedStream stream) {
  return DeriveSeed(scenario_seed, SeedRole::kEnvironment, static_cast<uint64_t>(stream));
}

}  // namespace unthrottle::drive
