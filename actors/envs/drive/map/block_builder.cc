#include "actors/envs/drive/map/block_builder.h"

#include <cmath>
#include <stdexcept>

#include "actors/envs/drive/map/blocks.h"

namespace unthrottle::drive {
namespace {

constexpr double kSidewalkWidth = 2.0;     // PGDrivableAreaProperty.SIDEWALK_WIDTH, m
constexpr double kSidewalkLineDist = 0.6;  // SIDEWALK_LINE_DIST, m

}  // namespace

void BendStraight(const Lane& previous, double following_length, double radius, double angle,
                  bool clockwise, Lane* bend, Lane* straight) {
  const double side = clockwise ? 1.0 : -1.0;
  const Vec2 center = previous.Position(previous.length(), side * radius);
  const Vec2 right = RightOf(previous.direction());
  const double start_phase = std::atan2(right.y, right.x) + (clockwise ? kPi : 0.0);
  *bend = Lane::Circular(center, radius, start_phase, angle, clockwise, previous.width());
  const Vec2 end = bend->Position(bend->length(), 0);
  *straight = Lane::Straight(end, end + following_length * Heading(bend->HeadingAt(bend->length())),
                             previous.width());
}

BlockBuilder::BlockBuilder(Map* map, int block_index, char type)
    : map_(map),
      index_(block_index),
      type_(type),
      first_road_(static_cast<int>(map->network.roads().size())) {}

int BlockBuilder::RoadNode(int part, int k) {
  return map_->network.Node(std::to_string(index_) + type_ + std::to_string(part) + "_" +
                            std::to_string(k) + "_");
}

int BlockBuilder::NewNode() { return RoadNode(part_, part_nodes_[part_]++); }

int BlockBuilder::RoadFrom(const Lane& rightmost, int lane_num, int from, int to, bool check,
                           LineType center, LineType side, LineType inner) {
  Road road;
  road.from = from;
  road.to = to;
  road.block = index_;
  road.negative = map_->network.NodeName(from)[0] == '-';
  const double w = rightmost.width();
  for (int i = 0; i < lane_num; ++i) {
    // Lane i sits (lane_num - 1 - i) widths left of the rightmost lane.
    Lane lane = rightmost.Shifted(-(lane_num - 1 - i) * w);
    lane.left_line = i == 0 ? center : inner;
    lane.right_line = i == lane_num - 1 ? side : inner;
    road.lanes.push_back(lane);
  }
  if (check) Check(rightmost, kSidewalkWidth + kSidewalkLineDist + w / 2);
  return map_->network.AddRoad(std::move(road));
}

int BlockBuilder::RoadFromLeft(const Lane& leftmost, int lane_num, int from, int to,
                               LineType line) {
  Road road;
  road.from = from;
  road.to = to;
  road.block = index_;
  road.negative = map_->network.NodeName(from)[0] == '-';
  for (int i = 0; i < lane_num; ++i) {
    Lane lane = leftmost.Shifted(i * leftmost.width());
    lane.left_line = lane.right_line = line;
    road.lanes.push_back(lane);
  }
  return map_->network.AddRoad(std::move(road));
}

int BlockBuilder::SingleLane(const Lane& lane, int from, int to, LineType left, LineType right,
                             bool check) {
  Road road;
  road.from = from;
  road.to = to;
  road.block = index_;
  road.negative = map_->network.NodeName(from)[0] == '-';
  road.lanes.push_back(lane);
  road.lanes.back().left_line = left;
  road.lanes.back().right_line = right;
  if (check) Check(lane, 0.95 * lane.width() / 2);
  return map_->network.AddRoad(std::move(road));
}

int BlockBuilder::Adverse(int positive_road, bool check, LineType center, LineType side,
                          LineType inner) {
  RoadNetwork& net = map_->network;
  const Road positive = net.road(positive_road);
  const Lane& ref = positive.lanes.back();
  const int n = static_cast<int>(positive.lanes.size());
  const double w = ref.width();
  Lane mirrored;
  if (!ref.circular()) {
    mirrored = Lane::Straight(ref.Position(ref.length(), -(2 * n - 1) * w),
                              ref.Position(0, -(2 * n - 1) * w), w);
  } else {
    const double end_phase = ref.start_phase() + (ref.clockwise() ? -ref.angle() : ref.angle());
    const double radius =
        ref.clockwise() ? ref.radius() + (2 * n - 1) * w : ref.radius() - (2 * n - 1) * w;
    mirrored = Lane::Circular(ref.center(), radius, end_phase, ref.angle(), !ref.clockwise(), w);
  }
  const int from = net.NegativeNode(positive.to);
  const int to = net.NegativeNode(positive.from);
  return RoadFrom(mirrored, n, from, to, check, center, side, inner);
}

bool BlockBuilder::Crosses(const Lane& lane, double lateral) const {
  const RoadNetwork& net = map_->network;
  for (int r = 0; r < first_road_; ++r) {
    const Road& road = net.road(r);
    for (int i = 1; i < static_cast<int>(lane.length()); ++i) {
      const Vec2 p = lane.Position(i, lateral);
      if (p.x < road.min_x || p.x > road.max_x || p.y < road.min_y || p.y > road.max_y) continue;
      for (const Lane& other : road.lanes) {
        double s, r_lat;
        other.LocalCoordinates(p, &s, &r_lat);
        if (std::fabs(r_lat) <= other.width() / 2 && s >= 0 && s <= other.length()) return true;
      }
    }
  }
  return false;
}

void BlockBuilder::SetLines(int road, int lane, LineType left, LineType right) {
  Lane& l = map_->network.mutable_road(road).lanes[lane];
  l.left_line = left;
  l.right_line = right;
}

std::vector<int> BlockBuilder::RemoveRoads(const std::function<bool(const Road&)>& drop) {
  RoadNetwork& net = map_->network;
  const int end = static_cast<int>(net.roads().size());
  std::vector<Road> kept;
  std::vector<int> remap(end, -1);
  for (int r = 0; r < first_road_; ++r) remap[r] = r;
  for (int r = first_road_; r < end; ++r) {
    if (drop(net.road(r))) continue;
    remap[r] = first_road_ + static_cast<int>(kept.size());
    kept.push_back(net.road(r));
  }
  net.Truncate(first_road_);
  for (Road& road : kept) net.AddRoad(std::move(road));
  return remap;
}

Block BlockBuilder::Finish() const {
  Block block;
  block.type = type_;
  block.first_road = first_road_;
  block.end_road = static_cast<int>(map_->network.roads().size());
  return block;
}

bool BuildBlock(Map* map, int index, char id, const Socket& socket, Rng& rng) {
  BlockBuilder builder(map, index, id);
  Block block;
  switch (id) {
    case 'S':
      BuildStraight(builder, socket, rng, &block);
      break;
    case 'C':
      BuildCurve(builder, socket, rng, &block);
      break;
    case 'r':
      BuildInRamp(builder, socket, rng, &block);
      break;
    case 'R':
      BuildOutRamp(builder, socket, rng, &block);
      break;
    case 'X':
      BuildIntersection(builder, socket, rng, /*t_type=*/-1, &block);
      break;
    case 'T':
      BuildIntersection(builder, socket, rng, static_cast<int>(rng.UniformIndex(3)), &block);
      break;
    case 'O':
      BuildRoundabout(builder, socket, rng, &block);
      break;
    default:
      throw std::invalid_argument(std::string("drive map: block id '") + id +
                                  "' is not built by this environment");
  }
  block.pre_socket = socket;
  if (builder.crossed()) {
    map->network.Truncate(block.first_road);
    return false;
  }
  map->blocks.push_back(block);
  return true;
}

}  // namespace unthrottle::drive
