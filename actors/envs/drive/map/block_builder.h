#pragma once
// Building one PG block into a map: its roads (each with its negative twin), its sockets, and
// the overlap test against the blocks built before it (MetaDrive's CreateRoadFrom,
// CreateAdverseRoad and check_lane_on_road in component/pgblock/create_pg_block_utils.py).

#include <functional>
#include <string>

#include "actors/envs/drive/map/map.h"
#include "common/seeding.h"

namespace unthrottle::drive {

// create_bend_straight: an arc leaving the end of the straight lane `previous` (radius on the
// lane's centre line, `angle` rad, clockwise = a right turn), then a straight of
// `following_length` metres along the arc's end tangent.
void BendStraight(const Lane& previous, double following_length, double radius, double angle,
                  bool clockwise, Lane* bend, Lane* straight);

class BlockBuilder {
 public:
  BlockBuilder(Map* map, int block_index, char type);

  // Node names follow MetaDrive's road_node: "<index><id><part>_<k>_".
  void SetPart(int part) { part_ = part; }
  int RoadNode(int part, int k);
  // The next node of the current part.
  int NewNode();
  // Adds the road from -> to with `lane_num` lanes: `rightmost` and its copies shifted one
  // lane width at a time to the left. Lane 0's left line is `center`, the rightmost lane's
  // right line `side`, the others `inner`. With `check`, tests the rightmost lane shifted out
  // by the sidewalk margin against earlier blocks and records a crossing. Returns the road.
  int RoadFrom(const Lane& rightmost, int lane_num, int from, int to, bool check,
               LineType center = LineType::kContinuous, LineType side = LineType::kSide,
               LineType inner = LineType::kBroken);
  // The same from the leftmost lane, copies shifted to the right, all lines `line`
  // (CreateRoadFrom with toward_smaller_lane_index = False); unchecked.
  int RoadFromLeft(const Lane& leftmost, int lane_num, int from, int to, LineType line);
  // A one-lane road (ramps), checked 0.95 half-widths to its right when `check`.
  int SingleLane(const Lane& lane, int from, int to, LineType left, LineType right, bool check);
  // Adds the negative twin of `positive_road` (mirrored across its centre line), checked the
  // same way. Returns the road.
  int Adverse(int positive_road, bool check, LineType center = LineType::kContinuous,
              LineType side = LineType::kSide, LineType inner = LineType::kBroken);
  // Whether `lane`, shifted `lateral` metres to its right, crosses a lane of an earlier block
  // (sampled every metre).
  bool Crosses(const Lane& lane, double lateral) const;
  void Check(const Lane& lane, double lateral) {
    if (Crosses(lane, lateral)) crossed_ = true;
  }
  void SetLines(int road, int lane, LineType left, LineType right);
  // Removes the roads of this block for which `drop(road)` holds; returns the old-to-new road
  // index map (-1 for removed roads).
  std::vector<int> RemoveRoads(const std::function<bool(const Road&)>& drop);

  Map& map() { return *map_; }
  RoadNetwork& net() { return map_->network; }
  bool crossed() const { return crossed_; }
  // The block with its road range; sockets and respawn roads are the caller's to add.
  Block Finish() const;

 private:
  Map* map_;
  int index_;
  char type_;
  int first_road_;
  int part_ = 0;
  int part_nodes_[8] = {};
  bool crossed_ = false;
};

// Builds block `index` of type `id` on `socket`, drawing its parameters from `rng`. On
// success appends it to map->blocks and returns true; otherwise removes what it added.
bool BuildBlock(Map* map, int index, char id, const Socket& socket, Rng& rng);

}  // namespace unthrottle::drive
