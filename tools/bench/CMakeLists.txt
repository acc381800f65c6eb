# Benchmarks: throughput of the wire against Cyclone's own ddsperf.
add_executable(unthrottle-bench-transport transport_bench.cc)
target_link_libraries(unthrottle-bench-transport PRIVATE unthrottle_common CLI11::CLI11)
include(${CMAKE_CURRENT_SOURCE_DIR}/learner_bench.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/e2e_bench.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/pendulum_bench.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/drive_env_bench.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/drive_study_bench.cmake)
