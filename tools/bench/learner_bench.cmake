# The learner's update benchmark; included from tools/bench/CMakeLists.txt (paths relative to
# this file, so it can be included from anywhere).
find_package(fmt REQUIRED)
add_executable(unthrottle-bench-update ${CMAKE_CURRENT_LIST_DIR}/update_bench.cc)
target_link_libraries(unthrottle-bench-update PRIVATE unthrottle_learner Eigen3::Eigen CLI11::CLI11 fmt::fmt)
