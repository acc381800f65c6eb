#pragma once
// MetaDrive's IDMPolicy (policy/idm_policy.py) for traffic cars: IDM longitudinal control in
// km/h whose output is used directly as the throttle/brake action, two PIDs for steering on
// the target lane, and the rule-based lane changes (forced when the next road has fewer
// lanes; overtaking when the neighbour lane's leader is faster).

#include <vector>

#include "actors/envs/drive/map/map.h"
#include "actors/envs/drive/navigation.h"
#include "actors/envs/drive/vehicle/vehicle.h"
#include "common/seeding.h"

namespace unthrottle::drive {

// What a policy sees of another vehicle.
struct RoadUser {
  Vec2 position;
  Vec2 velocity;  // m/s
  double heading = 0;
  double speed_km_h = 0;
  LaneRef lane;  // its localised lane
};

// The per-step PID of MetaDrive (utils/math PIDController): returns
// -(kp e + ki sum(e) + kd (e - e_prev)).
class Pid {
 public:
  Pid(double kp, double ki, double kd) : kp_(kp), ki_(ki), kd_(kd) {}
  double Result(double error);

 private:
  double kp_, ki_, kd_;
  double previous_ = 0, integral_ = 0;
};

class IdmPolicy {
 public:
  static constexpr double kNormalSpeed = 30;  // km/h, target speed
  static constexpr double kCreepSpeed = 5;    // km/h
  static constexpr double kMaxSpeed = 100;    // km/h, assumed speed of an empty lane
  static constexpr double kMaxLongDist = 30;  // m, front/back search range
  static constexpr double kDistanceWanted = 10;
  static constexpr double kTimeWanted = 1.5;
  static constexpr double kAccFactor = 1.0;
  static constexpr double kDeaccFactor = -5.0;
  static constexpr double kDelta = 10.0;
  static constexpr int kLaneChangeFreq = 50;              // steps
  static constexpr double kSafeLaneChangeDistance = 15;   // m
  static constexpr double kLaneChangeSpeedIncrease = 10;  // km/h
  static constexpr double kPerceptionRadius = 50;         // m, the lidar broad phase

  // The overtake timer starts at a random step in [0, LANE_CHANGE_FREQ).
  explicit IdmPolicy(uint64_t seed)
      : rng_(seed), overtake_timer_(static_cast<int>(rng_.UniformIndex(kLaneChangeFreq))) {}

  // The action [steering, throttle_brake] in [-1, 1]^2 for `self` (index `self_index` in
  // `users`, which it skips), given the others within 50 m.
  void Act(const Map& map, const Vehicle& vehicle, const Navigation& nav,
           const std::vector<RoadUser>& users, int self_index, double action[2]);

 private:
  struct Neighbours;
  bool MoveToNextRoad(const Map& map, const Navigation& nav);
  Neighbours FindNeighbours(const Map& map, const std::vector<RoadUser>& users, int self_index,
                            Vec2 position, LaneRef lane, int lane_count);

  Rng rng_;
  Pid heading_pid_{1.7, 0.01, 3.5};
  Pid lateral_pid_{0.3, 0.002, 0.05};
  LaneRef routing_;
  double target_speed_ = kNormalSpeed;
  int overtake_timer_ = 0;
  std::vector<int> nearby_;  // scratch: indices of the users within kPerceptionRadius
};

}  // namespace unthrottle::drive
