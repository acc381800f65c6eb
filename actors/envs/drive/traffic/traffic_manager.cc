#include "actors/envs/drive/traffic/traffic_manager.h"

#include <algorithm>
#include <cmath>

namespace unthrottle::drive {
namespace {

struct Slot {
  LaneRef lane;
  double s;
};

// Fisher-Yates with the scenario's generator.
template <class T>
void Shuffle(std::vector<T>* items, Rng& rng) {
  for (size_t i = items->size(); i > 1; --i)
    std::swap((*items)[i - 1], (*items)[rng.UniformIndex(i)]);
}

// The route of a traffic car (auto_assign_task): to the ego's destination from a positive
// road; from a negative one to the end of the first block's socket's negative road, "->>".
std::vector<int> TrafficRoute(const Map& map, int road) {
  const Road& r = map.network.road(road);
  const int goal = r.negative ? map.network.FindNode("->>") : map.destination;
  std::vector<int> route = map.network.ShortestPath(r.from, goal);
  if (route.size() < 2) route = {r.from, r.to};
  return route;
}

}  // namespace

std::vector<int> SpawnRoads(const Map& map, const Block& block) {
  std::vector<int> roads;
  if (block.type == 'X' || block.type == 'T') return block.respawn_roads;
  if (block.type == 'O') {
    roads = block.respawn_roads;
    roads.insert(roads.end(), block.ring_roads.begin(), block.ring_roads.end());
    return roads;
  }
  for (int r = block.first_road; r < block.end_road; ++r) {
    // InRampOnStraight leaves out its socket road.
    if (block.type == 'r' && r == block.sockets.front().positive_road) continue;
    if (!map.network.road(r).negative) roads.push_back(r);
  }
  for (int r : block.respawn_roads) {
    if (std::find(roads.begin(), roads.end(), r) == roads.end()) roads.push_back(r);
  }
  return roads;
}

void TrafficManager::Reset(const Map& map, double density, uint64_t seed) {
  cars_.clear();
  triggers_.clear();
  next_block_ = 0;
  if (std::fabs(density) < 1e-2) return;  // TrafficManager.reset: no traffic at all
  Rng rng(seed);
  const RoadNetwork& net = map.network;
  for (size_t b = 1; b < map.blocks.size(); ++b) {
    const Block& block = map.blocks[b];
    const std::vector<int> roads = SpawnRoads(map, block);
    std::vector<Slot> slots;
    double total_length = 0;
    for (int r : roads) {
      for (int l = 0; l < static_cast<int>(net.road(r).lanes.size()); ++l) {
        const double length = net.road(r).lanes[l].length();
        total_length += length;
        const int count = static_cast<int>(length / kVehicleGap);
        for (int k = 0; k < count; ++k) slots.push_back({LaneRef{r, l}, k * kVehicleGap});
      }
    }
    const int spawn_points = static_cast<int>(std::floor(total_length / kVehicleGap));
    const int wanted = static_cast<int>(std::floor(spawn_points * density));
    Shuffle(&slots, rng);
    const int n = std::min<int>(wanted, static_cast<int>(slots.size()));
    for (int k = 0; k < n; ++k) {
      const Slot& slot = slots[k];
      TrafficCar car;
      car.vehicle = Vehicle(MakeVehicleParams(SampleTrafficClass(rng), rng));
      const Lane& lane = net.lane(slot.lane);
      car.vehicle.Place(lane.Position(slot.s, 0), lane.HeadingAt(slot.s));
      car.nav.Reset(map, slot.lane, TrafficRoute(map, slot.lane.road));
      car.nav.Update(map, car.vehicle.state().position, car.vehicle.state().heading);
      car.policy = IdmPolicy(rng.NextU64());
      car.block = static_cast<int>(b);
      cars_.push_back(std::move(car));
    }
    triggers_.push_back({block.pre_socket.positive_road, static_cast<int>(b)});
  }
}

void TrafficManager::BeforeStep(const Map& map, int ego_road, const std::vector<RoadUser>& users) {
  if (next_block_ < triggers_.size() && triggers_[next_block_].road == ego_road) {
    const int block = triggers_[next_block_].block;
    for (TrafficCar& car : cars_) {
      if (car.block == block) car.active = true;
    }
    ++next_block_;
  }
  for (size_t i = 0; i < cars_.size(); ++i) {
    TrafficCar& car = cars_[i];
    if (!car.active || car.removed) continue;
    double action[2];
    car.policy.Act(map, car.vehicle, car.nav, users, static_cast<int>(i) + 1, action);
    car.vehicle.ApplyAction(action[0], action[1]);
  }
}

void TrafficManager::Tick(double dt) {
  for (TrafficCar& car : cars_) {
    if (car.active && !car.removed) car.vehicle.Tick(dt);
  }
}

void TrafficManager::AfterStep(const Map& map) {
  for (TrafficCar& car : cars_) {
    if (!car.active || car.removed) continue;
    car.nav.Update(map, car.vehicle.state().position, car.vehicle.state().heading);
    if (!car.nav.on_lane()) car.removed = true;
  }
}

}  // namespace unthrottle::drive
