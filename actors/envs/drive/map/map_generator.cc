// GenerateMap: MetaDrive's BIG search (component/algorithm/BIG.py) and the PG blocks
// (component/pgblock/*.py) for the block types listed in SupportedBlockIds.

#include <algorithm>
#include <cctype>
#include <cmath>
#include <stdexcept>
#include <string>

#include "actors/envs/drive/map/block_builder.h"
#include "actors/envs/drive/map/map.h"
#include "actors/envs/drive/scenario_seeds.h"
#include "common/seeding.h"

namespace unthrottle::drive {
namespace {

constexpr int kMaxTrial = 5;  // BIG.MAX_TRIAL: builds of one sampled block before backtracking
constexpr int kMaxSearchSteps = 20000;  // a guard against configurations that cannot close
constexpr double kEntranceLength = 10;  // FirstPGBlock.ENTRANCE_LENGTH, m

struct BlockShare {
  char id;
  double probability;  // BLOCK_TYPE_DISTRIBUTION_V2
};
constexpr BlockShare kDistribution[] = {{'C', 0.30}, {'S', 0.10}, {'r', 0.10}, {'R', 0.10},
                                        {'X', 0.15}, {'T', 0.15}, {'O', 0.10}};

bool Supported(char id) { return SupportedBlockIds().find(id) != std::string::npos; }

// A block id drawn from the V2 distribution, restricted to the supported ids.
char SampleBlockId(Rng& rng) {
  double total = 0;
  for (const auto& share : kDistribution) {
    if (Supported(share.id)) total += share.probability;
  }
  double u = rng.Uniform() * total;
  for (const auto& share : kDistribution) {
    if (!Supported(share.id)) continue;
    if (u < share.probability) return share.id;
    u -= share.probability;
  }
  return 'C';
}

void BuildFirstBlock(Map* map, double exit_length) {
  BlockBuilder builder(map, 0, 'I');
  const int n1 = map->network.Node(">");
  const int n2 = map->network.Node(">>");
  const int n3 = map->network.Node(">>>");
  const Lane basic = Lane::Straight({0, 0}, {kEntranceLength, 0}, map->lane_width);
  const int spawn = builder.RoadFrom(basic, map->lane_num, n1, n2, /*check=*/false);
  builder.Adverse(spawn, /*check=*/false);
  const Lane next = basic.Extended(exit_length - kEntranceLength);
  const int exit = builder.RoadFrom(next, map->lane_num, n2, n3, /*check=*/false);
  const int exit_negative = builder.Adverse(exit, /*check=*/false);
  Block block = builder.Finish();
  block.sockets.push_back({exit, exit_negative});
  map->blocks.push_back(block);
  map->spawn_road = spawn;
}

// The ghost boxes of every continuous and side line, 4 m long along the line. As
// PGBlock.create_in_world, a lane contributes its left line, and the road's last lane its
// right line too.
void BuildContinuousLines(Map* map) {
  constexpr double kSegment = 4.0;
  for (const Road& road : map->network.roads()) {
    std::vector<LineSegment> segments;
    for (size_t k = 0; k < road.lanes.size(); ++k) {
      const Lane& lane = road.lanes[k];
      for (int side = 0; side < (k + 1 == road.lanes.size() ? 2 : 1); ++side) {
        const LineType type = side == 0 ? lane.left_line : lane.right_line;
        if (type != LineType::kContinuous && type != LineType::kSide) continue;
        const double r = (side == 0 ? -0.5 : 0.5) * lane.width();
        Vec2 previous = lane.Position(0, r);
        for (double s = kSegment;; s += kSegment) {
          const double at = std::min(s, lane.length());
          const Vec2 p = lane.Position(at, r);
          segments.push_back({previous, p});
          previous = p;
          if (at >= lane.length()) break;
        }
      }
    }
    map->continuous_lines.push_back(std::move(segments));
  }
}

}  // namespace

const std::string& SupportedBlockIds() {
  static const std::string ids = "SCrRXTO";
  return ids;
}

double BlockProbability(char id) {
  for (const auto& share : kDistribution) {
    if (share.id == id) return share.probability;
  }
  return 0;
}

Map GenerateMap(const MapConfig& config, uint64_t seed) {
  if (!(config.lane_width > 0) || !std::isfinite(config.lane_width)) {
    throw std::invalid_argument("drive.lane_width: must be > 0 (got " +
                                std::to_string(config.lane_width) + ")");
  }
  if (config.lane_num < 1 || config.lane_num > 5) {
    throw std::invalid_argument("drive.lane_num: must be in [1, 5] (got " +
                                std::to_string(config.lane_num) + ")");
  }
  if (!(config.exit_length > kEntranceLength)) {
    throw std::invalid_argument("drive.exit_length: must exceed 10 m (got " +
                                std::to_string(config.exit_length) + ")");
  }
  std::string sequence;  // empty: random types
  int count = 0;
  if (!config.map.empty() && std::isdigit(static_cast<unsigned char>(config.map[0]))) {
    for (char c : config.map) {
      if (!std::isdigit(static_cast<unsigned char>(c))) {
        throw std::invalid_argument("drive.map: '" + config.map +
                                    "' is neither a block count nor a string of block ids");
      }
    }
    count = std::stoi(config.map);
  } else {
    for (char c : config.map) {
      if (!Supported(c)) {
        throw std::invalid_argument("drive.map: unknown or unsupported block id '" +
                                    std::string(1, c) + "' in '" + config.map +
                                    "' (supported: " + SupportedBlockIds() + ")");
      }
    }
    sequence = config.map;
    count = static_cast<int>(sequence.size());
  }

  Map map;
  map.lane_width = config.lane_width;
  map.lane_num = config.lane_num;
  BuildFirstBlock(&map, config.exit_length);

  // BIG's search (BIG.py): a sampled block keeps its type and socket and is rebuilt with new
  // parameters up to MAX_TRIAL times; then the search goes back and rebuilds the block before
  // it, and so on; from the first block it samples a new one.
  struct Attempt {
    char type;
    Socket socket;
    Rng rng;  // the block's own parameter stream (MetaDrive's per-block seed)
    int trials = 0;
  };
  enum class Next { kForward, kDestructCurrent, kSearchSibling, kBack };
  Rng rng(ScenarioStream(seed, SeedStream::kMap));
  std::vector<Attempt> stack;  // stack[i] builds block i + 1
  Next next = Next::kForward;
  auto construct = [&](Attempt& attempt) {
    ++attempt.trials;
    return BuildBlock(&map, static_cast<int>(stack.size()), attempt.type, attempt.socket,
                      attempt.rng);
  };
  int steps = 0;
  while (!(static_cast<int>(stack.size()) == count && next == Next::kForward)) {
    if (++steps > kMaxSearchSteps) {
      throw std::runtime_error("drive map: no layout found for '" + config.map + "', seed " +
                               std::to_string(seed));
    }
    switch (next) {
      case Next::kForward: {
        const char id = sequence.empty() ? SampleBlockId(rng) : sequence[stack.size()];
        Block& previous = map.blocks.back();
        const Socket socket = previous.sockets[rng.UniformIndex(previous.sockets.size())];
        // get_socket of intersections and roundabouts: the chosen exit's incoming road stops
        // being a respawn road, even if this block is then rejected.
        auto& respawn = previous.respawn_roads;
        respawn.erase(std::remove(respawn.begin(), respawn.end(), socket.negative_road),
                      respawn.end());
        stack.push_back({id, socket, Rng(rng.NextU64())});
        next = construct(stack.back()) ? Next::kForward : Next::kDestructCurrent;
        break;
      }
      case Next::kDestructCurrent:
        // BuildBlock has removed the rejected roads already.
        next = stack.back().trials < kMaxTrial ? Next::kSearchSibling : Next::kBack;
        break;
      case Next::kSearchSibling:
        if (stack.empty()) {
          next = Next::kForward;
        } else if (stack.back().trials < kMaxTrial) {
          next = construct(stack.back()) ? Next::kForward : Next::kDestructCurrent;
        } else {
          next = Next::kBack;
        }
        break;
      case Next::kBack:
        stack.pop_back();
        if (!stack.empty()) {
          map.network.Truncate(map.blocks.back().first_road);
          map.blocks.pop_back();
        }
        next = Next::kSearchSibling;
        break;
    }
  }
  for (const Block& block : map.blocks) map.block_ids += block.type;
  BuildContinuousLines(&map);

  // NodeNetworkNavigation.auto_assign_task: an exit of the last block, drawn per scenario.
  Rng destination_rng(ScenarioStream(seed, SeedStream::kDestination));
  const Block& last = map.blocks.back();
  const Socket& exit = last.sockets[destination_rng.UniformIndex(last.sockets.size())];
  map.destination = map.network.road(exit.positive_road).to;
  map.route = map.network.ShortestPath(map.network.Node(">"), map.destination);
  if (map.route.size() < 2) {
    throw std::logic_error("drive map: no route from the start to the destination, seed " +
                           std::to_string(seed));
  }
  return map;
}

}  // namespace unthrottle::drive
