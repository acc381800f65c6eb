# The `unthrottle` front-end command.
add_executable(unthrottle
  main.cc
  bench_command.cc
  monitor_command.cc
  study_command.cc)
target_link_libraries(unthrottle PRIVATE unthrottle_deploy unthrottle_study CLI11::CLI11)
