#include "actors/envs/drive/route_follower.h"

#include <algorithm>
#include <cmath>

namespace unthrottle::drive {

void RouteFollower::Act(const actors::DriveEnv& env, float action[2]) const {
  constexpr double kLookAhead = 8.0;  // m
  const Map& map = env.map();
  const Navigation& nav = env.navigation();
  const VehicleState& state = env.ego().state();
  const Road* road = &map.network.road(nav.current_road());
  const Lane* lane = &road->lanes[road->lanes.size() / 2];
  double s, r;
  lane->LocalCoordinates(state.position, &s, &r);
  double look = s + kLookAhead;
  if (look > lane->length() && nav.next_road() >= 0) {
    look -= lane->length();
    road = &map.network.road(nav.next_road());
    lane = &road->lanes[road->lanes.size() / 2];
  }
  const Vec2 target = lane->Position(std::min(look, lane->length() + 10), 0);
  const Vec2 d = target - state.position;
  const double alpha = WrapToPi(std::atan2(d.y, d.x) - state.heading);
  const double wheelbase = env.ego().params().wheelbase();
  const double delta = std::atan2(2 * wheelbase * std::sin(alpha), Norm(d));
  const double max_steer = env.ego().params().max_steering_deg * kPi / 180;
  action[0] = static_cast<float>(std::clamp(delta / max_steer, -1.0, 1.0));
  action[1] = env.ego().speed_km_h() < target_km_h_ ? 0.5f : 0.0f;
}

}  // namespace unthrottle::drive
