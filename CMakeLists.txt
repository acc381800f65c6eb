cmake_minimum_required(VERSION 3.25)
project(unthrottle VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
# -march=native: Eigen's AVX-512 kernels are the reason the fast paths exist; the
# binaries are built on the machine that runs them (deploy/setup.sh).
option(UNTHROTTLE_NATIVE "Build for the host CPU (-march=native)" ON)
if(UNTHROTTLE_NATIVE)
  add_compile_options(-march=native)
  # GCC 12.2 (Debian 12) miscompiles with AVX-512 enabled: a std::vector<float> initialised
  # from {1,1,1,1,0,0,0,0} reads back as eight ones at -O2 (a ymm broadcast where an xmm one
  # is needed). AVX2 and FMA stay on; clang 14, which deploy/setup.sh uses, gets AVX-512
  # right and makes the Eigen learner about twice as fast.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
    add_compile_options(-mno-avx512f)
  endif()
endif()
add_compile_options(-Wall -Wextra -Wno-unused-parameter)
# clang's thread-safety analysis, as errors, for the targets that lock (common/mutex.h):
# target_compile_options(<target> PRIVATE ${UNTHROTTLE_THREAD_SAFETY}).
set(UNTHROTTLE_THREAD_SAFETY $<$<CXX_COMPILER_ID:Clang>:-Wthread-safety>
                             $<$<CXX_COMPILER_ID:Clang>:-Werror=thread-safety>)
# libFuzzer targets (tests/fuzz, tools/fuzz/run_fuzzers.sh): clang only, and every library
# instrumented for coverage, ASan and UBSan. Build only the fuzz_* targets in such a tree.
option(UNTHROTTLE_FUZZ "Build the libFuzzer fuzz targets (clang; instruments everything)" OFF)
if(UNTHROTTLE_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "UNTHROTTLE_FUZZ needs clang (CC=clang-14 CXX=clang++-14)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Threads REQUIRED)
find_package(Protobuf REQUIRED)
find_package(CycloneDDS REQUIRED)
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(CLI11 REQUIRED)
find_package(Torch REQUIRED)
find_package(GTest REQUIRED)

# Where every executable and shared library lands, so the launcher finds the role binaries
# beside itself and the learner its LibTorch backend module.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

include_directories(${CMAKE_SOURCE_DIR})

enable_testing()

# Dependencies point one way: proto, common  <-  actors, replay, learner  <-  deploy, tools.
add_subdirectory(proto)
add_subdirectory(common)
add_subdirectory(actors)
add_subdirectory(replay)
add_subdirectory(learner)
add_subdirectory(deploy)
add_subdirectory(tools)
add_subdirectory(tests)
