# Steps per second of the drive environment (actors/envs/drive); included from
# tools/bench/CMakeLists.txt.
add_executable(unthrottle-bench-drive-env ${CMAKE_CURRENT_LIST_DIR}/drive_env_bench.cc)
target_link_libraries(unthrottle-bench-drive-env PRIVATE unthrottle_env_drive CLI11::CLI11)
