#pragma once
// The road graph of a map (MetaDrive's NodeRoadNetwork): named nodes, directed roads between
// them, each road a list of parallel lanes. Lane 0 of a road is its leftmost lane (next to the
// yellow centre line); the last one is next to the sidewalk. Every road has a negative twin
// (a, b) -> (-b, -a) driving the other way.

#include <string>
#include <unordered_map>
#include <vector>

#include "actors/envs/drive/map/lane.h"

namespace unthrottle::drive {

struct Road {
  int from = -1;  // node ids
  int to = -1;
  std::vector<Lane> lanes;
  int block = -1;         // index of the block that built it
  bool negative = false;  // the returning direction of a block
  // Axis-aligned bounds of the lane surfaces plus 1 m (metres), for broad-phase queries.
  double min_x = 0, max_x = 0, min_y = 0, max_y = 0;
};

struct LaneRef {
  int road = -1;
  int lane = -1;
  bool valid() const { return road >= 0; }
  bool operator==(const LaneRef& o) const { return road == o.road && lane == o.lane; }
  bool operator!=(const LaneRef& o) const { return !(*this == o); }
};

class RoadNetwork {
 public:
  // The id of the node with this name, created on first use.
  int Node(const std::string& name);
  // The id of the node with this name, or -1.
  int FindNode(const std::string& name) const;
  const std::string& NodeName(int id) const { return node_names_[id]; }
  // The id of the node "-name" (the negative twin's node).
  int NegativeNode(int id) { return Node("-" + node_names_[id]); }

  // Adds a road; returns its index. Computes its bounds.
  int AddRoad(Road road);
  // Removes every road with index >= count (backtracking in map generation).
  void Truncate(size_t count);
  // The road from -> to, or -1.
  int FindRoad(int from, int to) const;
  // The roads leaving `node`.
  const std::vector<int>& RoadsFrom(int node) const;
  // Breadth-first shortest node path from -> to (both included); empty when unreachable.
  std::vector<int> ShortestPath(int from, int to) const;

  const std::vector<Road>& roads() const { return roads_; }
  const Road& road(int i) const { return roads_[i]; }
  // For changing line types only (the bounds stay).
  Road& mutable_road(int i) { return roads_[i]; }
  const Lane& lane(LaneRef ref) const { return roads_[ref.road].lanes[ref.lane]; }

  // Ray localisation: the lanes whose surface contains p (|r| <= width / 2, s within 1 m of
  // [0, length], as MetaDrive's lane hulls), sorted by MetaDrive's lane.distance (|r| plus how
  // far s lies outside [0, length]); with heading_filter only those whose direction at p is
  // within 90 degrees of `heading`. Returns whether any surface contains p, whatever the filter.
  bool LanesAt(Vec2 p, double heading, bool heading_filter, std::vector<LaneRef>* out) const;

 private:
  std::vector<std::string> node_names_;
  std::unordered_map<std::string, int> node_ids_;
  std::vector<Road> roads_;
  std::vector<std::vector<int>> roads_from_;
};

}  // namespace unthrottle::drive
