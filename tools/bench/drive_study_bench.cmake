# The driving study's run throughput and projected wall time (`unthrottle bench drive-study`).
add_executable(unthrottle-bench-drive-study drive_study_bench.cc)
target_link_libraries(unthrottle-bench-drive-study PRIVATE unthrottle_cli)
