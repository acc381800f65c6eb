# The monitor: joins runs as a read-only observer and aggregates what they publish (state),
# apart from how it is shown (dashboard, JSON lines). The CLI glue is tools/cli/monitor_command.
add_library(unthrottle_monitor STATIC
  counter_rate.cc
  curve_file.cc
  dashboard.cc
  json_lines.cc
  monitor.cc
  run_discovery.cc
  run_snapshot.cc
  run_state.cc
  run_watcher.cc
  sparkline.cc)
target_link_libraries(unthrottle_monitor PUBLIC unthrottle_common unthrottle_wire)
