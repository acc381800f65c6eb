# End-to-end run throughput against the bare update cost.
add_executable(unthrottle-bench-e2e e2e_bench.cc)
target_link_libraries(unthrottle-bench-e2e PRIVATE unthrottle_deploy unthrottle_study CLI11::CLI11)
