# The `unthrottle` front-end command: a library of subcommands (tests drive them too) and main.
add_library(unthrottle_cli STATIC
  bench_command.cc
  drive_study_command.cc
  monitor_command.cc
  plot_command.cc
  study_command.cc)
target_link_libraries(unthrottle_cli PUBLIC unthrottle_deploy unthrottle_study unthrottle_monitor
                      CLI11::CLI11)
# The driving study's checked-in configurations (tools/study/drive_*.txtpb) and its shipped
# warm checkpoint (data/drive_warm).
cmake_path(SET UNTHROTTLE_STUDY_CONFIG_DIR NORMALIZE ${CMAKE_CURRENT_SOURCE_DIR}/../study)
cmake_path(SET UNTHROTTLE_SHIPPED_WARM_DIR NORMALIZE ${CMAKE_CURRENT_SOURCE_DIR}/../../data/drive_warm)
set_source_files_properties(drive_study_command.cc PROPERTIES COMPILE_DEFINITIONS
  "UNTHROTTLE_STUDY_CONFIG_DIR=\"${UNTHROTTLE_STUDY_CONFIG_DIR}\";UNTHROTTLE_SHIPPED_WARM_DIR=\"${UNTHROTTLE_SHIPPED_WARM_DIR}\"")

add_executable(unthrottle main.cc)
target_link_libraries(unthrottle PRIVATE unthrottle_cli)
