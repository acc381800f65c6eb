#include "actors/envs/drive/traffic/idm_policy.h"

#include <algorithm>
#include <cmath>

namespace unthrottle::drive {
namespace {

// AbstractLane.is_previous_lane_of: `next` starts within 0.1 m of where `lane` ends.
bool LaneLeadsTo(const RoadNetwork& net, LaneRef lane, LaneRef next) {
  if (!lane.valid() || !next.valid()) return false;
  return Norm(net.lane(lane).end() - net.lane(next).start()) < 0.1;
}

double NotZero(double x) {
  constexpr double kEps = 1e-2;
  if (std::fabs(x) > kEps) return x;
  return x >= 0 ? kEps : -kEps;
}

double Longitudinal(const Lane& lane, Vec2 p) {
  double s, r;
  lane.LocalCoordinates(p, &s, &r);
  return s;
}

}  // namespace

double Pid::Result(double error) {
  const double d = error - previous_;
  previous_ = error;
  integral_ += error;
  return -(kp_ * error + ki_ * integral_ + kd_ * d);
}

// FrontBackObjects: the nearest user ahead of and behind the vehicle in its lane and the two
// neighbour lanes ([left, own, right]); distances are centre to centre along the lane, m.
struct IdmPolicy::Neighbours {
  bool exists[3] = {false, false, false};
  int front[3] = {-1, -1, -1};
  int back[3] = {-1, -1, -1};
  double front_distance[3] = {0, 0, 0};
  double back_distance[3] = {0, 0, 0};
};

IdmPolicy::Neighbours IdmPolicy::FindNeighbours(const Map& map, const std::vector<RoadUser>& users,
                                                int self_index, Vec2 position, LaneRef lane,
                                                int lane_count) {
  const RoadNetwork& net = map.network;
  // The others within the 50 m broad phase (by centre distance), which is all MetaDrive's IDM
  // sees; anything nearer than 30 m along a lane is inside it.
  nearby_.clear();
  for (int j = 0; j < static_cast<int>(users.size()); ++j) {
    if (j == self_index) continue;
    const Vec2 d = users[j].position - position;
    if (d.x * d.x + d.y * d.y <= kPerceptionRadius * kPerceptionRadius) nearby_.push_back(j);
  }
  Neighbours nb;
  LaneRef lanes[3] = {LaneRef{}, lane, LaneRef{}};
  if (lane_count > 0) {
    if (lane.lane > 0) lanes[0] = {lane.road, lane.lane - 1};
    if (lane.lane + 1 < lane_count) lanes[2] = {lane.road, lane.lane + 1};
  }
  for (int i = 0; i < 3; ++i) {
    if (!lanes[i].valid()) continue;
    nb.exists[i] = true;
    nb.front_distance[i] = kMaxLongDist;
    nb.back_distance[i] = kMaxLongDist;
    const Lane& l = net.lane(lanes[i]);
    const double current = Longitudinal(l, position);
    const double left = l.length() - current;
    bool front_here = false, back_here = false;
    for (int j : nearby_) {
      const RoadUser& u = users[j];
      if (u.lane == lanes[i]) {
        const double d = Longitudinal(l, u.position) - current;
        if (nb.front_distance[i] > d && d > 0) {
          nb.front_distance[i] = d;
          nb.front[i] = j;
          front_here = true;
        }
        if (d < 0 && std::fabs(d) < nb.back_distance[i]) {
          nb.back_distance[i] = std::fabs(d);
          nb.back[i] = j;
          back_here = true;
        }
      } else if (!front_here && LaneLeadsTo(net, lanes[i], u.lane)) {
        const double d = Longitudinal(net.lane(u.lane), u.position) + left;
        if (nb.front_distance[i] > d && d > 0) {
          nb.front_distance[i] = d;
          nb.front[i] = j;
        }
      } else if (!back_here && LaneLeadsTo(net, u.lane, lanes[i])) {
        const Lane& ul = net.lane(u.lane);
        const double d = ul.length() - Longitudinal(ul, u.position) + current;
        if (nb.back_distance[i] > d) {
          nb.back_distance[i] = d;
          nb.back[i] = j;
        }
      }
    }
  }
  return nb;
}

bool IdmPolicy::MoveToNextRoad(const Map& map, const Navigation& nav) {
  const RoadNetwork& net = map.network;
  const int road = nav.current_road();
  const int lane_count = static_cast<int>(net.road(road).lanes.size());
  if (!routing_.valid()) {
    routing_ = nav.lane();
    return routing_.road == road;
  }
  if (routing_.road != road) {
    // As MetaDrive, literally: the first lane of the new reference road that continues the
    // routing lane OR whose road starts where the routing road ends (has_connection), so
    // usually lane 0 for this one step; the next call switches to the car's own lane.
    const bool connected = net.road(routing_.road).to == net.road(road).from;
    for (int l = 0; l < lane_count; ++l) {
      if (LaneLeadsTo(net, routing_, {road, l}) || connected) {
        routing_ = {road, l};
        return true;
      }
    }
    return false;
  }
  if (nav.lane().road == road && nav.lane() != routing_) {
    routing_ = nav.lane();
    overtake_timer_ = static_cast<int>(rng_.UniformIndex(kLaneChangeFreq / 2));
  }
  return true;
}

void IdmPolicy::Act(const Map& map, const Vehicle& vehicle, const Navigation& nav,
                    const std::vector<RoadUser>& users, int self_index, double action[2]) {
  const RoadNetwork& net = map.network;
  const Vec2 position = vehicle.state().position;
  const double speed = vehicle.speed_km_h();
  const bool routed = MoveToNextRoad(map, nav);

  int front = -1;
  double front_distance = kMaxLongDist;
  LaneRef target = routing_;
  if (routed) {
    // lane_change_policy.
    const int road = nav.current_road();
    const int count = static_cast<int>(net.road(road).lanes.size());
    const Neighbours nb = FindNeighbours(map, users, self_index, position, routing_, count);
    std::vector<int> allowed(count);
    for (int i = 0; i < count; ++i) allowed[i] = i;
    const int next = nav.next_road();
    const int next_count = next >= 0 ? static_cast<int>(net.road(next).lanes.size()) : count;
    bool decided = false;
    if (count - next_count > 0) {
      allowed.clear();
      if (LaneLeadsTo(net, {road, 0}, {next, 0})) {
        for (int i = 0; i < next_count; ++i) allowed.push_back(i);
      } else {
        for (int i = count - next_count; i < count; ++i) allowed.push_back(i);
      }
      const int idx = routing_.lane;
      if (std::find(allowed.begin(), allowed.end(), idx) == allowed.end()) {
        decided = true;
        const bool to_left = idx > allowed.back();
        const int side = to_left ? 0 : 2;
        if (nb.back_distance[side] < kSafeLaneChangeDistance || nb.front_distance[side] < 5) {
          target_speed_ = kCreepSpeed;
          front = nb.front[1];
          front_distance = nb.front_distance[1];
        } else {
          target_speed_ = kNormalSpeed;
          front = nb.front[side];
          front_distance = nb.front_distance[side];
          target = {road, idx + (to_left ? -1 : 1)};
        }
      }
    }
    if (!decided && std::fabs(speed - kNormalSpeed) > 3 && nb.front[1] >= 0 &&
        std::fabs(users[nb.front[1]].speed_km_h - kNormalSpeed) > 3 &&
        overtake_timer_ > kLaneChangeFreq) {
      auto side_speed = [&](int side, double* out) {
        if (nb.front[side] >= 0) {
          *out = users[nb.front[side]].speed_km_h;
          return true;
        }
        if (nb.exists[side] && nb.front_distance[side] > kSafeLaneChangeDistance &&
            nb.back_distance[side] > kSafeLaneChangeDistance) {
          *out = kMaxSpeed;
          return true;
        }
        return false;
      };
      const double front_speed = users[nb.front[1]].speed_km_h;
      double left_speed, right_speed;
      const bool has_left = side_speed(0, &left_speed);
      const bool has_right = side_speed(2, &right_speed);
      const auto allowed_lane = [&](int idx) {
        return std::find(allowed.begin(), allowed.end(), idx) != allowed.end();
      };
      if (has_left && left_speed - front_speed > kLaneChangeSpeedIncrease &&
          allowed_lane(routing_.lane - 1)) {
        decided = true;
        front = nb.front[0];
        front_distance = nb.front_distance[0];
        target = {road, routing_.lane - 1};
      } else if (has_right && right_speed - front_speed > kLaneChangeSpeedIncrease &&
                 allowed_lane(routing_.lane + 1)) {
        decided = true;
        front = nb.front[2];
        front_distance = nb.front_distance[2];
        target = {road, routing_.lane + 1};
      }
    }
    if (!decided) {
      target_speed_ = kNormalSpeed;
      ++overtake_timer_;
      front = nb.front[1];
      front_distance = nb.front_distance[1];
    }
  } else {
    const Neighbours nb = FindNeighbours(map, users, self_index, position, routing_, 0);
    front = nb.front[1];
    front_distance = nb.front_distance[1];
  }

  // steering_control: heading error at s + 1 and lateral offset on the target lane.
  const Lane& lane = net.lane(target);
  double s, r;
  lane.LocalCoordinates(position, &s, &r);
  const double heading_error = WrapToPi(lane.HeadingAt(s + 1) - vehicle.state().heading);
  const double steering = heading_pid_.Result(-heading_error) + lateral_pid_.Result(-r);

  // acceleration: IDM in km/h.
  double acc = kAccFactor * (1 - std::pow(std::max(speed, 0.0) / target_speed_, kDelta));
  if (front >= 0) {
    const RoadUser& f = users[front];
    const double dv =
        Dot(3.6 * (vehicle.state().velocity - f.velocity), Heading(vehicle.state().heading));
    const double ab = -kAccFactor * kDeaccFactor;
    const double gap = kDistanceWanted + speed * kTimeWanted + speed * dv / (2 * std::sqrt(ab));
    const double ratio = gap / NotZero(front_distance);
    acc -= kAccFactor * ratio * ratio;
  }
  action[0] = std::clamp(steering, -1.0, 1.0);
  action[1] = std::clamp(acc, -1.0, 1.0);
}

}  // namespace unthrottle::drive
