#pragma once
// A scripted driver for tests, pictures and benchmarks: pure pursuit on the middle lane of the
// route's reference roads, 8 m ahead, with a bang-bang speed hold. It knows nothing about
// traffic.

#include "actors/envs/drive/drive_env.h"

namespace unthrottle::drive {

class RouteFollower {
 public:
  explicit RouteFollower(double target_km_h = 40) : target_km_h_(target_km_h) {}
  // [steering, throttle_brake] for the environment's current state.
  void Act(const actors::DriveEnv& env, float action[2]) const;

 private:
  double target_km_h_;
};

}  // namespace unthrottle::drive
