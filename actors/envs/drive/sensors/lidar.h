#pragma once
// MetaDrive's Lidar (component/sensors/lidar.py) in 2-D: rays from the vehicle centre against
// the footprints of the other vehicles (the only lidar-visible bodies of the default map; at
// 1.2 m every class is hit), plus the "num_others" features of the nearest of them.

#include <vector>

#include "actors/envs/drive/map/vec2.h"

namespace unthrottle::drive {

// An oriented footprint seen by the sensor.
struct Obstacle {
  Vec2 center;
  double heading = 0;  // rad
  double half_length = 0;
  double half_width = 0;
  Vec2 velocity;  // m/s, world frame
};

class Lidar {
 public:
  static constexpr int kNumLasers = 240;
  static constexpr double kDistance = 50;  // m

  // Ray i leaves at heading + i * 2 pi / 240 (counter-clockwise: ray 0 forward, 60 left,
  // 120 back, 180 right); out[i] = hit distance / 50, 1 without a hit. Only obstacles
  // overlapping the 50 m circle are cast against, and for each only the rays inside its
  // angular span (as MetaDrive's broad phase and lidar mask), which does not change values.
  static void Cast(Vec2 origin, double heading, const std::vector<Obstacle>& obstacles, float* out);

  // The obstacles whose footprint overlaps the 50 m circle (the broad phase), as indices.
  static void Nearby(Vec2 origin, const std::vector<Obstacle>& obstacles, std::vector<int>* out);

  // get_surrounding_vehicles_info: the `num_others` nearest nearby obstacles by centre
  // distance, each [fwd/50, left/50, dvx/80, dvy/80] of relative position and relative
  // velocity in km/h in the ego frame, mapped by (v + 1) / 2 and clipped; missing ones are 0.
  static void OthersInfo(Vec2 origin, double heading, Vec2 velocity,
                         const std::vector<Obstacle>& obstacles, const std::vector<int>& nearby,
                         int num_others, double max_speed_km_h, float* out);
};

}  // namespace unthrottle::drive
