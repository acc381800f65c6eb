// Map generation: block types, overlap rejection, routes and determinism.

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <set>

#include "actors/envs/drive/map/map.h"

namespace unthrottle::drive {
namespace {

MapConfig Config(const std::string& map) {
  MapConfig config;
  config.map = map;
  return config;
}

TEST(DriveMapTest, FirstBlockHasMetaDrivesLayout) {
  const Map map = GenerateMap(Config("S"), 0);
  const RoadNetwork& net = map.network;
  const int spawn = net.FindRoad(net.FindNode(">"), net.FindNode(">>"));
  const int exit = net.FindRoad(net.FindNode(">>"), net.FindNode(">>>"));
  ASSERT_GE(spawn, 0);
  ASSERT_GE(exit, 0);
  EXPECT_EQ(spawn, map.spawn_road);
  const Road& road = net.road(spawn);
  ASSERT_EQ(road.lanes.size(), 3u);
  // Lane i at y = (n - 1 - i) w: 7, 3.5, 0; lane 0 carries the yellow centre line.
  EXPECT_NEAR(road.lanes[0].start().y, 7.0, 1e-9);
  EXPECT_NEAR(road.lanes[1].start().y, 3.5, 1e-9);
  EXPECT_NEAR(road.lanes[2].start().y, 0.0, 1e-9);
  EXPECT_NEAR(road.lanes[2].length(), 10.0, 1e-9);
  EXPECT_NEAR(net.road(exit).lanes[2].length(), 40.0, 1e-9);
  EXPECT_EQ(road.lanes[0].left_line, LineType::kContinuous);
  EXPECT_EQ(road.lanes[0].right_line, LineType::kBroken);
  EXPECT_EQ(road.lanes[2].right_line, LineType::kSide);
  // The opposite road's lane centres span y = 10.5 .. 17.5, lane 0 next to the centre line
  // at y = 8.75.
  const int opposite = net.FindRoad(net.FindNode("->>"), net.FindNode("->"));
  ASSERT_GE(opposite, 0);
  EXPECT_NEAR(net.road(opposite).lanes[0].start().y, 10.5, 1e-9);
  EXPECT_NEAR(net.road(opposite).lanes[2].start().y, 17.5, 1e-9);
  EXPECT_NEAR(net.road(opposite).lanes[0].HeadingAt(0), kPi, 1e-9);
}

TEST(DriveMapTest, SameSeedGivesTheSameMap) {
  for (uint64_t seed : {0u, 7u, 123u}) {
    const Map a = GenerateMap(Config("3"), seed);
    const Map b = GenerateMap(Config("3"), seed);
    ASSERT_EQ(a.block_ids, b.block_ids);
    ASSERT_EQ(a.network.roads().size(), b.network.roads().size());
    for (size_t r = 0; r < a.network.roads().size(); ++r) {
      const Road& ra = a.network.road(r);
      const Road& rb = b.network.road(r);
      ASSERT_EQ(ra.lanes.size(), rb.lanes.size());
      for (size_t l = 0; l < ra.lanes.size(); ++l) {
        EXPECT_EQ(ra.lanes[l].end().x, rb.lanes[l].end().x);
        EXPECT_EQ(ra.lanes[l].end().y, rb.lanes[l].end().y);
      }
    }
    EXPECT_EQ(a.route, b.route);
  }
  EXPECT_NE(GenerateMap(Config("3"), 1).network.road(4).lanes[0].end().x,
            GenerateMap(Config("3"), 2).network.road(4).lanes[0].end().x);
}

TEST(DriveMapTest, EverySupportedBlockTypeAppearsOverManySeeds) {
  std::map<char, int> counts;
  constexpr int kSeeds = 300;
  for (int seed = 0; seed < kSeeds; ++seed) {
    const Map map = GenerateMap(Config("3"), seed);
    ASSERT_EQ(map.blocks.size(), 4u);
    ASSERT_EQ(map.blocks[0].type, 'I');
    for (size_t b = 1; b < map.blocks.size(); ++b) ++counts[map.blocks[b].type];
  }
  double total = 0;
  for (char id : SupportedBlockIds()) total += BlockProbability(id);
  for (char id : SupportedBlockIds()) {
    const double expected = 3.0 * kSeeds * BlockProbability(id) / total;
    EXPECT_GT(counts[id], 0.5 * expected) << "block " << id;
    EXPECT_LT(counts[id], 1.5 * expected) << "block " << id;
  }
}

// Whether p is strictly inside a lane of `road` (its surface without the 1 m extensions).
bool InsideRoad(const Road& road, Vec2 p) {
  for (const Lane& lane : road.lanes) {
    double s, r;
    lane.LocalCoordinates(p, &s, &r);
    if (s > 0.5 && s < lane.length() - 0.5 && std::fabs(r) < lane.width() / 2 - 0.05) return true;
  }
  return false;
}

TEST(DriveMapTest, NoTwoRoadsOfDifferentBlocksOverlap) {
  for (const std::string& spec : {std::string("3"), std::string("CCCCC"), std::string("SCSCSC")}) {
    for (int seed = 0; seed < 60; ++seed) {
      const Map map = GenerateMap(Config(spec), seed);
      const auto& roads = map.network.roads();
      for (size_t a = 0; a < roads.size(); ++a) {
        for (size_t b = 0; b < roads.size(); ++b) {
          if (roads[a].block == roads[b].block) continue;
          for (const Lane& lane : roads[a].lanes) {
            for (int s = 1; s < static_cast<int>(lane.length()); ++s) {
              const Vec2 p = lane.Position(s, 0);
              ASSERT_FALSE(InsideRoad(roads[b], p))
                  << "map " << spec << " seed " << seed << ": road " << a << " (block "
                  << roads[a].block << ") runs over road " << b << " (block " << roads[b].block
                  << ") at (" << p.x << ", " << p.y << ")";
            }
          }
        }
      }
    }
  }
}

TEST(DriveMapTest, RouteConnectsTheStartToAnExitOfTheLastBlock) {
  for (int seed = 0; seed < 100; ++seed) {
    const Map map = GenerateMap(Config("3"), seed);
    const RoadNetwork& net = map.network;
    ASSERT_GE(map.route.size(), 2u);
    EXPECT_EQ(map.route.front(), net.FindNode(">"));
    EXPECT_EQ(map.route.back(), map.destination);
    for (size_t i = 0; i + 1 < map.route.size(); ++i) {
      EXPECT_GE(net.FindRoad(map.route[i], map.route[i + 1]), 0) << "seed " << seed;
    }
    bool on_exit = false;
    for (const Socket& socket : map.blocks.back().sockets) {
      on_exit |= net.road(socket.positive_road).to == map.destination;
    }
    EXPECT_TRUE(on_exit) << "seed " << seed;
    // Consecutive route roads join: each one starts where the previous one ends.
    for (size_t i = 0; i + 2 < map.route.size(); ++i) {
      const Road& a = net.road(net.FindRoad(map.route[i], map.route[i + 1]));
      const Road& b = net.road(net.FindRoad(map.route[i + 1], map.route[i + 2]));
      EXPECT_LT(Norm(a.lanes.front().end() - b.lanes.front().start()), 1e-6)
          << "seed " << seed << " blocks " << map.block_ids << ": " << net.NodeName(map.route[i])
          << " -> " << net.NodeName(map.route[i + 1]) << " -> " << net.NodeName(map.route[i + 2]);
      if (a.lanes.size() != b.lanes.size()) continue;  // a ramp's extra lane
      for (size_t l = 0; l < a.lanes.size(); ++l) {
        EXPECT_LT(Norm(a.lanes[l].end() - b.lanes[l].start()), 1e-6)
            << "seed " << seed << " blocks " << map.block_ids << " lane " << l << ": "
            << net.NodeName(map.route[i]) << " -> " << net.NodeName(map.route[i + 1]) << " -> "
            << net.NodeName(map.route[i + 2]);
      }
    }
  }
}

TEST(DriveMapTest, CurveRadiusAndAngleFollowTheParameterSpace) {
  for (int seed = 0; seed < 50; ++seed) {
    const Map map = GenerateMap(Config("C"), seed);
    const Road& bend = map.network.road(map.blocks[1].first_road);
    const Lane& rightmost = bend.lanes.back();
    ASSERT_TRUE(rightmost.circular());
    EXPECT_GE(rightmost.radius(), 25.0);
    EXPECT_LE(rightmost.radius(), 60.0);
    EXPECT_GE(rightmost.angle(), 45.0 * kPi / 180 - 1e-9);
    EXPECT_LE(rightmost.angle(), 135.0 * kPi / 180 + 1e-9);
    // The other lanes sit one lane width further out (right turn) or in (left turn).
    const double step = rightmost.clockwise() ? 3.5 : -3.5;
    EXPECT_NEAR(bend.lanes[1].radius(), rightmost.radius() + step, 1e-9);
  }
}

TEST(DriveMapTest, RejectsAnUnknownBlockId) {
  try {
    GenerateMap(Config("CQ"), 0);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'Q'"), std::string::npos) << e.what();
  }
  EXPECT_THROW(GenerateMap(Config("3x"), 0), std::invalid_argument);
  MapConfig narrow = Config("S");
  narrow.lane_num = 0;
  EXPECT_THROW(GenerateMap(narrow, 0), std::invalid_argument);
}

}  // namespace
}  // namespace unthrottle::drive
