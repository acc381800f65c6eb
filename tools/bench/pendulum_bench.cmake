# SAC training wall time on Pendulum-v1, a whole `unthrottle run` process; included from
# tools/bench/CMakeLists.txt.
add_executable(unthrottle-bench-pendulum ${CMAKE_CURRENT_LIST_DIR}/pendulum_bench.cc)
target_link_libraries(unthrottle-bench-pendulum PRIVATE unthrottle_deploy CLI11::CLI11)
add_dependencies(unthrottle-bench-pendulum unthrottle)
