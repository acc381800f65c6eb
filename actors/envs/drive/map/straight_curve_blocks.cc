// Straight (pgblock/straight.py) and Curve (pgblock/curve.py).

#include "actors/envs/drive/map/blocks.h"

namespace unthrottle::drive {

void BuildStraight(BlockBuilder& b, const Socket& socket, Rng& rng, Block* block) {
  const Road& pre = b.net().road(socket.positive_road);
  const Lane basic = pre.lanes.back();
  const int start = pre.to;
  const double length = rng.Uniform(40, 80);
  const int end = b.NewNode();
  const int road = b.RoadFrom(basic.Extended(length), b.map().lane_num, start, end, true);
  const int negative = b.Adverse(road, true);
  *block = b.Finish();
  block->sockets.push_back({road, negative});
}

void BuildCurve(BlockBuilder& b, const Socket& socket, Rng& rng, Block* block) {
  const Road& pre = b.net().road(socket.positive_road);
  const Lane basic = pre.lanes.back();
  const int start = pre.to;
  const double length = rng.Uniform(40, 80);
  const double radius = rng.Uniform(25, 60);
  const double angle = rng.Uniform(45, 135) * kPi / 180;
  const bool clockwise = rng.UniformIndex(2) == 1;
  Lane bend, straight;
  BendStraight(basic, length, radius, angle, clockwise, &bend, &straight);
  const int n = b.map().lane_num;
  const int middle = b.NewNode();
  const int end = b.NewNode();
  const int road1 = b.RoadFrom(bend, n, start, middle, true);
  b.Adverse(road1, true);
  const int road2 = b.RoadFrom(straight, n, middle, end, true);
  const int negative2 = b.Adverse(road2, true);
  *block = b.Finish();
  block->sockets.push_back({road2, negative2});
}

}  // namespace unthrottle::drive
