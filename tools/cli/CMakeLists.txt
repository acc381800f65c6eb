# The `unthrottle` front-end command: a library of subcommands (tests drive them too) and main.
add_library(unthrottle_cli STATIC
  bench_command.cc
  monitor_command.cc
  study_command.cc)
target_link_libraries(unthrottle_cli PUBLIC unthrottle_deploy unthrottle_study unthrottle_monitor
                      CLI11::CLI11)

add_executable(unthrottle main.cc)
target_link_libraries(unthrottle PRIVATE unthrottle_cli)
