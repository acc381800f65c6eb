#pragma once
// A procedurally generated map (MetaDrive's PGMap): the first block plus `map` random blocks,
// each attached to a socket of an earlier one, a destination on an exit of the last block and
// the route to it.

#include <cstdint>
#include <string>
#include <vector>

#include "actors/envs/drive/map/road_network.h"

namespace unthrottle::drive {

// Where a block can be continued: the last road of an exit and its negative twin.
struct Socket {
  int positive_road = -1;
  int negative_road = -1;
};

struct Block {
  // MetaDrive's block id: 'I' first, 'S' straight, 'C' curve, 'r' in-ramp, 'R' out-ramp,
  // 'X' intersection, 'T' T-intersection, 'O' roundabout.
  char type = 'I';
  Socket pre_socket;  // the socket of an earlier block it attaches to (none for 'I')
  std::vector<Socket> sockets;
  int first_road = 0;  // the roads it built: [first_road, end_road)
  int end_road = 0;
  // Incoming roads at its exits (intersection and roundabout cross traffic; the ramp of an
  // in-ramp), which trigger-mode traffic spawns on. The exit a later block attaches to loses
  // its incoming road here (InterSection/Roundabout.get_socket).
  std::vector<int> respawn_roads;
  // A roundabout's ring stretches ("intermediate_spawn_places"), traffic spawn roads too.
  std::vector<int> ring_roads;
};

struct MapConfig {
  // A number: that many random blocks after the first. Otherwise a string of block ids.
  std::string map = "3";
  double lane_width = 3.5;  // m
  int lane_num = 3;         // lanes per direction
  double exit_length = 50;  // m, the first block's length
};

// A piece of a continuous (yellow centre or white edge) line: MetaDrive builds each such line
// as boxes 0.075 m wide between points 4 m apart along it.
struct LineSegment {
  Vec2 a, b;
};

struct Map {
  RoadNetwork network;
  std::vector<Block> blocks;
  double lane_width = 3.5;
  int lane_num = 3;
  std::string block_ids;   // e.g. "ICSX"
  int spawn_road = -1;     // (">", ">>")
  int destination = -1;    // node: the end of the final road
  std::vector<int> route;  // node path from ">" to the destination
  // The continuous-line segments of each road (index as network.roads()).
  std::vector<std::vector<LineSegment>> continuous_lines;
};

// Builds the map of `seed` (BIG search with MetaDrive's block-type distribution, parameter
// spaces, overlap rejection with 5 trials per block and backtracking). The same config and
// seed always give the same map. Throws std::invalid_argument on a bad config (unknown block
// id, negative count, lane_num outside [1, 5], non-positive width).
Map GenerateMap(const MapConfig& config, uint64_t seed);

// Block ids that GenerateMap can build, and the probability of each for a random block.
const std::string& SupportedBlockIds();
double BlockProbability(char id);

}  // namespace unthrottle::drive
