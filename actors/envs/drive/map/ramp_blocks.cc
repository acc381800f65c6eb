// InRampOnStraight and OutRampOnStraight (pgblock/ramp.py of MetaDrive 0.4.3, with its
// "merge and split" parts): the ramp joins or leaves through a 10-degree S-bend, an
// acceleration / deceleration lane of `length` U(20, 40) m beside the road, and a slanted
// straight lane of `extension_length` U(20, 40) m between that lane and the road's rightmost
// lane (an ExtendingLane in MetaDrive, whose variable width is disabled there, so a plain
// straight lane of full width).

#include <cmath>

#include "actors/envs/drive/map/blocks.h"

namespace unthrottle::drive {
namespace {

constexpr double kRadius = 40;                          // Ramp.RADIUS, m
constexpr double kAngle = 10;                           // Ramp.ANGLE, degrees
constexpr double kConnectPartLen = 20;                  // m
constexpr double kRampLen = 15;                         // m
constexpr double kInRampExtraPart = 10;                 // InRampOnStraight.EXTRA_PART, m
constexpr double kInRampSocketLen = 20;                 // InRampOnStraight.SOCKET_LEN, m
constexpr double kOutRampExtraLen = 15;                 // OutRampOnStraight.EXTRA_LEN, m
constexpr LineType kRampLines = LineType::kContinuous;  // Ramp.LANE_TYPE, both sides

double Longitude() {
  const double a = kAngle * kPi / 180;
  return std::sin(a) * kRadius * 2 + std::cos(a) * kConnectPartLen + kRampLen;
}

}  // namespace

void BuildInRamp(BlockBuilder& b, const Socket& socket, Rng& rng, Block* block) {
  const int n = b.map().lane_num;
  const double w = b.map().lane_width;
  const Road pre = b.net().road(socket.positive_road);
  const double length = rng.Uniform(20, 40);
  const double extension = rng.Uniform(20, 40);
  const double a = kAngle * kPi / 180;
  const LineType left_of_right = n == 1 ? LineType::kContinuous : LineType::kBroken;

  // Part 0: the main road beside the ramp, the acceleration part and the socket; the right
  // edge is a plain continuous line (no sidewalk) on all three.
  b.SetPart(0);
  const Lane extend_lane = pre.lanes.back().Extended(Longitude() + kInRampExtraPart);
  const int extend_end = b.NewNode();
  const int extend = b.RoadFrom(extend_lane, n, pre.to, extend_end, true, LineType::kContinuous,
                                LineType::kContinuous);
  b.SetLines(extend, n - 1, left_of_right, LineType::kContinuous);
  b.Adverse(extend, true);
  const Lane acc_side_lane = extend_lane.Extended(length + extension);
  const int acc_end = b.NewNode();
  const int acc = b.RoadFrom(acc_side_lane, n, extend_end, acc_end, true, LineType::kContinuous,
                             LineType::kContinuous);
  b.Adverse(acc, true);
  b.SetLines(acc, n - 1, left_of_right, LineType::kBroken);
  const Lane socket_lane = acc_side_lane.Extended(kInRampSocketLen);
  const int socket_end = b.NewNode();
  const int socket_road = b.RoadFrom(socket_lane, n, acc_end, socket_end, true,
                                     LineType::kContinuous, LineType::kContinuous);
  const int socket_negative = b.Adverse(socket_road, true);

  // Part 1: a 15 m straight beside the road, left then right by 10 degrees, the acceleration
  // lane beside the road, and the slanted merge into its rightmost lane.
  b.SetPart(1);
  const double lateral = (1 - std::cos(a)) * kRadius * 2 + std::sin(a) * kConnectPartLen;
  const Lane straight =
      Lane::Straight(extend_lane.Position(kInRampExtraPart, lateral + w),
                     extend_lane.Position(kInRampExtraPart + kRampLen, lateral + w), w);
  const int r0 = b.NewNode();
  const int r1 = b.NewNode();
  const int ramp = b.SingleLane(straight, r0, r1, kRampLines, kRampLines, true);
  Lane bend1, connect;
  BendStraight(straight, kConnectPartLen, kRadius, a, /*clockwise=*/false, &bend1, &connect);
  const int r2 = b.NewNode();
  const int r3 = b.NewNode();
  b.SingleLane(bend1, r1, r2, kRampLines, kRampLines, true);
  b.SingleLane(connect, r2, r3, kRampLines, kRampLines, true);
  Lane bend2, acc_lane;
  BendStraight(connect, length, kRadius, a, /*clockwise=*/true, &bend2, &acc_lane);
  b.SingleLane(bend2, r3, extend_end, kRampLines, kRampLines, true);
  const int r4 = b.NewNode();
  b.SingleLane(acc_lane, extend_end, r4, LineType::kNone, LineType::kContinuous, true);
  const Lane merge =
      Lane::Straight(acc_lane.end(), acc_lane.Position(acc_lane.length() + extension, -w), w);
  b.SingleLane(merge, r4, acc_end, LineType::kNone, LineType::kContinuous, false);

  *block = b.Finish();
  block->sockets.push_back({socket_road, socket_negative});
  block->respawn_roads.push_back(ramp);
}

void BuildOutRamp(BlockBuilder& b, const Socket& socket, Rng& rng, Block* block) {
  const int n = b.map().lane_num;
  const double w = b.map().lane_width;
  const Road pre = b.net().road(socket.positive_road);
  const double length = rng.Uniform(20, 40);
  const double extension = rng.Uniform(20, 40);
  const double a = kAngle * kPi / 180;
  const LineType left_of_right = n == 1 ? LineType::kContinuous : LineType::kBroken;

  // Part 0: the deceleration part and the road beside the ramp, which is also the socket.
  b.SetPart(0);
  const Lane dec_lane = pre.lanes.back().Extended(length + extension);
  const int dec_end = b.NewNode();
  const int dec =
      b.RoadFrom(dec_lane, n, pre.to, dec_end, true, LineType::kContinuous, LineType::kContinuous);
  b.Adverse(dec, true);
  b.SetLines(dec, n - 1, left_of_right, LineType::kBroken);
  const Lane extend_lane = dec_lane.Extended(Longitude() + kOutRampExtraLen);
  const int extend_end = b.NewNode();
  const int extend = b.RoadFrom(extend_lane, n, dec_end, extend_end, true, LineType::kContinuous,
                                LineType::kContinuous);
  const int extend_negative = b.Adverse(extend, true);

  // Part 1: the slanted split from the rightmost lane, the deceleration lane beside the road,
  // right then left by 10 degrees, and a 15 m straight that ends.
  b.SetPart(1);
  const Lane split = Lane::Straight(dec_lane.Position(0, 0), dec_lane.Position(extension, w), w);
  const int r0 = b.NewNode();
  b.SingleLane(split, pre.to, r0, LineType::kNone, LineType::kContinuous, false);
  const Lane deacc = Lane::Straight(split.end(), dec_lane.Position(dec_lane.length(), w), w);
  b.SingleLane(deacc, r0, dec_end, LineType::kNone, LineType::kContinuous, true);
  Lane bend1, connect;
  BendStraight(deacc, kConnectPartLen, kRadius, a, /*clockwise=*/true, &bend1, &connect);
  const int r1 = b.NewNode();
  const int r2 = b.NewNode();
  b.SingleLane(bend1, dec_end, r1, kRampLines, kRampLines, true);
  b.SingleLane(connect, r1, r2, kRampLines, kRampLines, true);
  Lane bend2, straight;
  BendStraight(connect, kRampLen, kRadius, a, /*clockwise=*/false, &bend2, &straight);
  const int r3 = b.NewNode();
  const int r4 = b.NewNode();
  b.SingleLane(bend2, r2, r3, kRampLines, kRampLines, true);
  b.SingleLane(straight, r3, r4, kRampLines, kRampLines, true);

  *block = b.Finish();
  block->sockets.push_back({extend, extend_negative});
}

}  // namespace unthrottle::drive
