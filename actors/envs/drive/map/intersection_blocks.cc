// StdInterSection (pgblock/std_intersection.py, intersection.py) and StdTInterSection
// (t_intersection.py). Four parts, one per arm, counter-clockwise from the entry: each part
// adds from its incoming road a right turn (radius 10 m on the rightmost lane), the straight
// crossing (2 r + (2n - 1) w long) and a left turn (radius r + n w on lane 0), then the exit
// road of the next arm (35 m) with its negative twin, which is the next part's incoming road.

#include <deque>

#include "actors/envs/drive/map/blocks.h"

namespace unthrottle::drive {
namespace {

constexpr double kRadius = 10;      // INTERSECTION radius (constant), m
constexpr double kExitLength = 35;  // EXIT_PART_LENGTH, m
constexpr double kAngle = kPi / 2;  // 90 degrees

}  // namespace

void BuildIntersection(BlockBuilder& b, const Socket& socket, Rng& rng, int t_type, Block* block) {
  (void)rng;  // StdInterSection has no random parameter: radius 10, change_lane_num 0
  const int n = b.map().lane_num;
  const double w = b.map().lane_width;
  RoadNetwork& net = b.net();
  // The arms' first nodes: right, straight, left, and back to where the block was entered.
  std::deque<int> nodes = {b.RoadNode(0, 0), b.RoadNode(1, 0), b.RoadNode(2, 0),
                           net.road(socket.negative_road).from};
  int attach = socket.positive_road;
  std::vector<Socket> exits;
  for (int part = 0; part < 4; ++part) {
    const Road incoming = net.road(attach);
    const int from = incoming.to;
    // Left turn.
    Lane left_bend, unused;
    BendStraight(incoming.lanes.front(), kExitLength, kRadius + n * w, kAngle, false, &left_bend,
                 &unused);
    b.RoadFromLeft(left_bend, n, from, nodes[2], LineType::kNone);
    // Straight across.
    const double straight_length = 2 * kRadius + (2 * n - 1) * w;
    b.RoadFrom(incoming.lanes.back().Extended(straight_length), n, from, nodes[1], false,
               LineType::kNone, LineType::kNone, LineType::kNone);
    // Right turn, checked half a lane to its right.
    Lane right_bend, right_straight;
    BendStraight(incoming.lanes.back(), kExitLength, kRadius, kAngle, true, &right_bend,
                 &right_straight);
    b.Check(right_bend, w / 2);
    b.RoadFrom(right_bend, n, from, nodes[0], false, LineType::kNone, LineType::kSide,
               LineType::kNone);
    nodes.push_back(nodes.front());
    nodes.pop_front();
    if (part == 3) break;
    const int exit = b.RoadFrom(right_straight, n, b.RoadNode(part, 0), b.RoadNode(part, 1), true);
    const int negative = b.Adverse(exit, true);
    exits.push_back({exit, negative});
    attach = negative;
  }

  if (t_type >= 0) {
    // Remove arm t_type: its exit, its incoming road and every turn into or out of it.
    const int arm_in = net.road(exits[t_type].negative_road).to;     // turns from the arm start
    const int arm_out = net.road(exits[t_type].positive_road).from;  // turns into it end
    const int exit_road = exits[t_type].positive_road;
    const int exit_negative = exits[t_type].negative_road;
    // The two roads across the arm's mouth get lines (t_intersection._change_vis).
    std::vector<Socket> all = exits;
    all.push_back(socket);
    const Socket& next = all[(t_type + 1) % 4];
    const Socket& last = all[(t_type + 3) % 4];
    int next_positive = next.positive_road, next_negative = next.negative_road;
    int last_positive = last.positive_road, last_negative = last.negative_road;
    if (t_type == 2) std::swap(next_positive, next_negative);
    if (t_type == 0) std::swap(last_positive, last_negative);
    const int across[2][2] = {{net.road(last_negative).to, net.road(next_positive).from},
                              {net.road(next_negative).to, net.road(last_positive).from}};
    for (int i = 0; i < 2; ++i) {
      const int road = net.FindRoad(across[i][0], across[i][1]);
      if (road < 0) continue;
      const int count = static_cast<int>(net.road(road).lanes.size());
      for (int k = 0; k < count; ++k) {
        const LineType outside = i == 0 ? LineType::kSide : LineType::kNone;
        b.SetLines(road, k, LineType::kNone, k == count - 1 ? outside : LineType::kNone);
      }
    }
    const int exit_from = net.road(exit_road).from, exit_to = net.road(exit_road).to;
    const int neg_from = net.road(exit_negative).from, neg_to = net.road(exit_negative).to;
    const std::vector<int> remap = b.RemoveRoads([&](const Road& r) {
      return r.from == arm_in || r.to == arm_out || (r.from == exit_from && r.to == exit_to) ||
             (r.from == neg_from && r.to == neg_to);
    });
    std::vector<Socket> kept;
    for (int i = 0; i < 3; ++i) {
      if (i == t_type) continue;
      kept.push_back({remap[exits[i].positive_road], remap[exits[i].negative_road]});
    }
    exits = kept;
  }
  *block = b.Finish();
  for (const Socket& s : exits) {
    block->sockets.push_back(s);
    block->respawn_roads.push_back(s.negative_road);
  }
}

}  // namespace unthrottle::drive
