#pragma once
// Trigger-mode traffic (MetaDrive's PGTrafficManager, manager/traffic_manager.py): at reset
// every block after the first gets floor(floor(sum of its spawn-lane lengths / 10) * density)
// cars on shuffled 10 m slots of its SpawnRoads; they stay parked (at rest, still solid and
// visible) until the ego's lane is on the block's entry road, then drive with IdmPolicy; a driving
// car leaves when its centre is off every lane.

#include <cstdint>
#include <vector>

#include "actors/envs/drive/map/map.h"
#include "actors/envs/drive/navigation.h"
#include "actors/envs/drive/traffic/idm_policy.h"
#include "actors/envs/drive/vehicle/vehicle.h"

namespace unthrottle::drive {

// The roads a block's trigger-mode cars are placed on (get_intermediate_spawn_lanes): its
// positive roads and respawn roads (an in-ramp without its socket road); only the respawn
// roads for intersections ("so that we won't spawn vehicles in the center of intersection");
// respawn roads and ring stretches for roundabouts.
std::vector<int> SpawnRoads(const Map& map, const Block& block);

struct TrafficCar {
  Vehicle vehicle;
  Navigation nav;
  IdmPolicy policy{0};
  int block = -1;
  bool active = false;   // triggered and driving
  bool removed = false;  // left the road
};

class TrafficManager {
 public:
  static constexpr double kVehicleGap = 10;  // m between candidate slots

  // Places the cars of `map` at `density` with randomness from `seed`.
  void Reset(const Map& map, double density, uint64_t seed);
  // Activates the next block's cars when `ego_road` is its entry road (one block per call),
  // then sets the actions of the driving cars. users[0] is the ego, users[1 + i] car i.
  void BeforeStep(const Map& map, int ego_road, const std::vector<RoadUser>& users);
  // One physics tick of the driving cars.
  void Tick(double dt);
  // Localises the driving cars and removes those off the road.
  void AfterStep(const Map& map);

  std::vector<TrafficCar>& cars() { return cars_; }
  const std::vector<TrafficCar>& cars() const { return cars_; }

 private:
  struct Trigger {
    int road;  // the entry road: the previous block's socket road
    int block;
  };
  std::vector<TrafficCar> cars_;
  std::vector<Trigger> triggers_;  // in block order
  size_t next_block_ = 0;
};

}  // namespace unthrottle::drive
