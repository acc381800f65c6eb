// The LibTorch backend is a module loaded on first use (learner/CMakeLists.txt): a binary that
// runs the Eigen backend never maps LibTorch, one that asks for the torch backend gets it, and
// a module that cannot be loaded is an error naming where it was looked for. Each test runs
// in a fresh process (a death test), since a process loads the module at most once.

#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <iostream>
#include <string>

#include "learner/backend.h"

namespace unthrottle::learner {
namespace {

bool LibTorchMapped() {
  std::ifstream maps("/proc/self/maps");
  std::string line;
  while (std::getline(maps, line))
    if (line.find("libtorch_cpu") != std::string::npos) return true;
  return false;
}

config::SacConfig Backend(const std::string& name) {
  config::SacConfig sac;
  sac.set_backend(name);
  return sac;
}

// Exit codes the child reports its finding with.
constexpr int kMapped = 3, kNotMapped = 4;

TEST(BackendModuleDeathTest, TheEigenBackendNeverLoadsLibTorch) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_EXIT(
      {
        auto backend = MakeLearnerBackend(2, 1, Backend("eigen"), 1);
        std::exit(LibTorchMapped() ? kMapped : kNotMapped);
      },
      ::testing::ExitedWithCode(kNotMapped), "");
}

TEST(BackendModuleDeathTest, TheTorchBackendLoadsItsModuleOnFirstUse) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_EXIT(
      {
        if (LibTorchMapped()) std::exit(1);
        auto backend = MakeLearnerBackend(2, 1, Backend("torch"), 1);
        std::exit(LibTorchMapped() && backend->updates() == 0 ? kMapped : kNotMapped);
      },
      ::testing::ExitedWithCode(kMapped), "");
}

TEST(BackendModuleDeathTest, AModuleThatCannotBeLoadedIsNamed) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_EXIT(
      {
        ::setenv("UNTHROTTLE_TORCH_BACKEND", "/nonexistent/libunthrottle_torch_backend.so", 1);
        try {
          MakeLearnerBackend(2, 1, Backend("torch"), 1);
        } catch (const std::runtime_error& error) {
          std::cerr << error.what() << std::endl;
          std::exit(kNotMapped);
        }
        std::exit(kMapped);
      },
      ::testing::ExitedWithCode(kNotMapped),
      "cannot load the LibTorch backend module\n  "
      "/nonexistent/libunthrottle_torch_backend.so: no such file");
}

}  // namespace
}  // namespace unthrottle::learner
