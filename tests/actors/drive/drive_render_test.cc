// The PNG writer and the top-down picture.

#include <gtest/gtest.h>
#include <zlib.h>

#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "actors/envs/drive/drive_env.h"
#include "actors/envs/drive/render/top_down.h"
#include "drive_test_util.h"

namespace unthrottle::drive {
namespace {

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

uint32_t U32(const std::string& b, size_t at) {
  return static_cast<uint32_t>(static_cast<uint8_t>(b[at])) << 24 |
         static_cast<uint32_t>(static_cast<uint8_t>(b[at + 1])) << 16 |
         static_cast<uint32_t>(static_cast<uint8_t>(b[at + 2])) << 8 |
         static_cast<uint8_t>(b[at + 3]);
}

// Decodes an 8-bit RGB PNG with filter 0 rows, as WritePng writes them, checking every CRC.
Image DecodePng(const std::string& b) {
  EXPECT_EQ(b.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  size_t at = 8;
  int width = 0, height = 0;
  std::string idat;
  while (at + 12 <= b.size()) {
    const uint32_t length = U32(b, at);
    const std::string type = b.substr(at + 4, 4);
    const std::string body = b.substr(at + 4, 4 + length);
    EXPECT_EQ(U32(b, at + 8 + length),
              crc32(0L, reinterpret_cast<const Bytef*>(body.data()), body.size()))
        << type;
    if (type == "IHDR") {
      width = static_cast<int>(U32(b, at + 8));
      height = static_cast<int>(U32(b, at + 12));
    } else if (type == "IDAT") {
      idat += b.substr(at + 8, length);
    }
    at += 12 + length;
  }
  std::string raw(static_cast<size_t>(height) * (width * 3 + 1), '\0');
  uLongf size = raw.size();
  EXPECT_EQ(uncompress(reinterpret_cast<Bytef*>(raw.data()), &size,
                       reinterpret_cast<const Bytef*>(idat.data()), idat.size()),
            Z_OK);
  Image image(width, height, Rgb{});
  for (int y = 0; y < height; ++y) {
    EXPECT_EQ(raw[y * (width * 3 + 1)], '\0');
    for (int x = 0; x < width; ++x) {
      const size_t i = y * (width * 3 + 1) + 1 + 3 * x;
      image.Set(x, y,
                Rgb{static_cast<uint8_t>(raw[i]), static_cast<uint8_t>(raw[i + 1]),
                    static_cast<uint8_t>(raw[i + 2])});
    }
  }
  return image;
}

TEST(DriveRenderTest, WritesAPngThatDecodesToTheSamePixels) {
  Image image(7, 5, Rgb{10, 20, 30});
  image.Set(3, 2, Rgb{200, 100, 50});
  const std::string path = ::testing::TempDir() + "/drive_render_small.png";
  WritePng(image, path);
  const Image back = DecodePng(ReadFile(path));
  ASSERT_EQ(back.width(), 7);
  ASSERT_EQ(back.height(), 5);
  EXPECT_EQ(back.rgb(), image.rgb());
}

TEST(DriveRenderTest, DrawsTheRoadTheEgoAndItsTrajectory) {
  actors::DriveEnv env(actors::drive_test::DriveConfig("CS", 0.2));
  std::vector<float> obs(env.spec().obs_dim);
  env.ResetScenario(2, obs.data());
  std::vector<Vec2> trajectory{env.ego().state().position};
  const float go[2] = {0.0f, 0.5f};
  for (int i = 0; i < 20; ++i) {
    env.Step(go, obs.data());
    trajectory.push_back(env.ego().state().position);
  }
  const View view = MapView(env.map(), 4, 10);
  const Image image = RenderTopDown(env.map(), view, trajectory, SceneCars(env));
  auto pixel = [&](Vec2 w) {
    return image.at(static_cast<int>((w.x - view.min.x) * 4),
                    static_cast<int>((view.max.y - w.y) * 4));
  };
  const Rgb ego = pixel(env.ego().state().position);
  EXPECT_GT(ego.r, 200);
  EXPECT_LT(ego.g, 60);
  const Rgb path = pixel(trajectory[0]);  // the start, behind the car now
  EXPECT_EQ(path.r, 255);
  EXPECT_EQ(path.g, 150);
  const Rgb road = pixel({40, 0.8});  // asphalt of the first block's rightmost lane
  EXPECT_EQ(road.r, 64);
  const Rgb ground = pixel({30, -8});  // beyond the sidewalk
  EXPECT_EQ(ground.g, 128);
  const std::string file = ::testing::TempDir() + "/drive_render_scene.png";
  WritePng(image, file);
  EXPECT_EQ(DecodePng(ReadFile(file)).rgb(), image.rgb());
}

TEST(DriveRenderTest, ReportsAnUnwritablePath) {
  const Image image(2, 2, Rgb{});
  try {
    WritePng(image, "/nonexistent-dir/x.png");
    FAIL() << "expected std::runtime_error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent-dir/x.png"), std::string::npos);
  }
}

}  // namespace
}  // namespace unthrottle::drive
