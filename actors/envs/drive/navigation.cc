#include "actors/envs/drive/navigation.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace unthrottle::drive {
namespace {

constexpr double kCurveRadiusMax = 60;  // BlockParameterSpace.CURVE radius max, m
constexpr double kCurveAngleMax = 135;  // degrees

float Clip01(double x) { return static_cast<float>(std::clamp(x, 0.0, 1.0)); }

}  // namespace

void Navigation::Reset(const Map& map, LaneRef lane, const std::vector<int>& route) {
  if (route.size() < 2) throw std::logic_error("drive navigation: a route needs 2 nodes");
  checkpoints_ = route;
  target_[0] = 0;
  target_[1] = 1;
  if (checkpoints_.size() <= 2) target_[1] = 0;
  lane_ = lane;
  on_lane_ = true;
  final_road_ = map.network.FindRoad(checkpoints_[checkpoints_.size() - 2], checkpoints_.back());
  current_road_ = map.network.FindRoad(checkpoints_[0], checkpoints_[1]);
  next_road_ =
      checkpoints_.size() > 2 ? map.network.FindRoad(checkpoints_[1], checkpoints_[2]) : -1;
  std::fill(info_, info_ + kInfoDim, 0.0f);
}

void Navigation::SetReferenceRoads(const Map& map) {
  const int c0 = checkpoints_[target_[0]];
  const int c1 = checkpoints_[target_[0] + 1];
  current_road_ = map.network.FindRoad(c0, c1);
  if (target_[0] == target_[1]) {
    next_road_ = -1;
  } else {
    next_road_ = map.network.FindRoad(checkpoints_[target_[1]], checkpoints_[target_[1] + 1]);
  }
}

void Navigation::Update(const Map& map, Vec2 position, double heading) {
  const RoadNetwork& net = map.network;
  on_lane_ = net.LanesAt(position, heading, /*heading_filter=*/true, &candidates_);
  // _get_current_lane: prefer the current reference road, then the next one, then the
  // closest candidate; keep the old lane when there is none.
  LaneRef found;
  for (const LaneRef& ref : candidates_) {
    if (ref.road == current_road_) {
      found = ref;
      break;
    }
  }
  if (!found.valid() && next_road_ >= 0) {
    for (const LaneRef& ref : candidates_) {
      if (ref.road == next_road_) {
        found = ref;
        break;
      }
    }
  }
  if (!found.valid() && !candidates_.empty()) found = candidates_.front();
  if (found.valid()) lane_ = found;

  // _update_target_checkpoints: switch when the localised lane starts at a later route node
  // and the vehicle is within 5 m of its start.
  if (target_[0] != target_[1]) {
    double s, r;
    net.lane(lane_).LocalCoordinates(position, &s, &r);
    const int start_node = net.road(lane_.road).from;
    const int last = static_cast<int>(checkpoints_.size()) - 1;
    if (s < kCkptUpdateRange) {
      for (int idx = target_[1]; idx < last; ++idx) {
        if (checkpoints_[idx] != start_node) continue;
        target_[0] = idx;
        target_[1] = idx + 1 == last ? idx : idx + 1;
        SetReferenceRoads(map);
        break;
      }
    }
  }
  FillCheckpointInfo(map, current_road_, position, heading, info_);
  FillCheckpointInfo(map, next_road_ >= 0 ? next_road_ : current_road_, position, heading,
                     info_ + 5);
}

void Navigation::FillCheckpointInfo(const Map& map, int road, Vec2 position, double heading,
                                    float* out) {
  const Lane& ref = map.network.road(road).lanes.front();
  // get_current_lane_num / _width: the current reference road's lane count, the localised
  // lane's width.
  const int n = static_cast<int>(map.network.road(current_road_).lanes.size());
  const double w = map.network.lane(lane_).width();
  const Vec2 point = ref.Position(ref.length(), (n / 2.0 - 0.5) * w);
  Vec2 d = point - position;
  const double norm = Norm(d);
  if (norm > kNaviPointDist) d = (kNaviPointDist / norm) * d;
  const Vec2 forward = Heading(heading);
  const Vec2 left = {-forward.y, forward.x};
  out[0] = Clip01((Dot(d, forward) / kNaviPointDist + 1) / 2);
  out[1] = Clip01((Dot(d, left) / kNaviPointDist + 1) / 2);
  double radius = 0, direction = 0, angle = 0;
  if (ref.circular()) {
    radius = ref.radius() / (kCurveRadiusMax + n * w);
    direction = ref.clockwise() ? 1.0 : -1.0;
    angle = ref.angle();
  }
  out[2] = Clip01(radius);
  out[3] = Clip01((direction + 1) / 2);
  out[4] = Clip01((angle * 180.0 / kPi / kCurveAngleMax + 1) / 2);
}

double Navigation::route_length(const Map& map) const {
  double total = 0;
  for (size_t i = 0; i + 1 < checkpoints_.size(); ++i) {
    const int road = map.network.FindRoad(checkpoints_[i], checkpoints_[i + 1]);
    total += map.network.road(road).lanes.front().length();
  }
  return total;
}

}  // namespace unthrottle::drive
