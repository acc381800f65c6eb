// The .npz / .npy reader on the expert's archive and on broken files.

#include "actors/envs/drive/expert/npz_reader.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <string>

#include "actors/envs/drive/expert/expert_policy.h"
#include "drive_test_util.h"

namespace unthrottle::drive {
namespace {

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

void WriteFile(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out << bytes;
}

std::string ErrorOf(const std::string& path) {
  try {
    ReadNpz(path);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

TEST(NpzReaderTest, ReadsTheExpertArchive) {
  const auto arrays = ReadNpz(actors::drive_test::ExpertPath());
  ASSERT_EQ(arrays.size(), 6u);
  EXPECT_EQ(arrays.at("default_policy/fc_1/kernel").shape, (std::vector<int64_t>{275, 256}));
  EXPECT_EQ(arrays.at("default_policy/fc_2/kernel").shape, (std::vector<int64_t>{256, 256}));
  EXPECT_EQ(arrays.at("default_policy/fc_out/kernel").shape, (std::vector<int64_t>{256, 4}));
  EXPECT_EQ(arrays.at("default_policy/fc_out/bias").shape, (std::vector<int64_t>{4}));
  double norm = 0;
  for (float v : arrays.at("default_policy/fc_1/kernel").data) norm += v * v;
  EXPECT_TRUE(std::isfinite(norm));
  EXPECT_GT(norm, 1.0);
}

TEST(NpzReaderTest, ParsesNpyHeaders) {
  std::string npy("\x93NUMPY\x01\x00", 8);
  std::string header = "{'descr': '<f8', 'fortran_order': False, 'shape': (3,), }";
  header.resize(118, ' ');
  header += '\n';
  npy += static_cast<char>(header.size() & 0xff);
  npy += static_cast<char>(header.size() >> 8);
  npy += header;
  const double values[3] = {1.5, -2.0, 3.25};
  npy.append(reinterpret_cast<const char*>(values), sizeof(values));
  const NpyArray array = ParseNpy(npy, "test");
  EXPECT_EQ(array.shape, (std::vector<int64_t>{3}));
  EXPECT_EQ(array.data, (std::vector<float>{1.5f, -2.0f, 3.25f}));
  EXPECT_THROW(ParseNpy(npy.substr(0, npy.size() - 1), "test"), std::runtime_error);
  std::string fortran = npy;
  fortran.replace(fortran.find("False"), 5, "True ");
  EXPECT_THROW(ParseNpy(fortran, "test"), std::runtime_error);
}

TEST(NpzReaderTest, NamesTheFileOfAMissingOrBrokenArchive) {
  EXPECT_NE(ErrorOf("/nonexistent/expert.npz").find("/nonexistent/expert.npz: cannot open"),
            std::string::npos);
  const std::string good = ReadFile(actors::drive_test::ExpertPath());
  const std::string truncated = ::testing::TempDir() + "/truncated.npz";
  WriteFile(truncated, good.substr(0, good.size() / 2));
  EXPECT_NE(ErrorOf(truncated).find(truncated), std::string::npos);
  // One flipped byte inside the first member's compressed data.
  std::string corrupt = good;
  corrupt[200] = static_cast<char>(corrupt[200] ^ 0x5a);
  const std::string corrupt_path = ::testing::TempDir() + "/corrupt.npz";
  WriteFile(corrupt_path, corrupt);
  const std::string error = ErrorOf(corrupt_path);
  EXPECT_NE(error.find("fc_1/kernel"), std::string::npos) << error;
  EXPECT_THROW(ExpertPolicy("/nonexistent/expert.npz"), std::runtime_error);
}

}  // namespace
}  // namespace unthrottle::drive
