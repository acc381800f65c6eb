# What the roles share that is not the wire: configuration, the run protocol's arithmetic, role
# names, the actors' step count as read off the topics, participant options, seeding, durable
# files, logging, role context, the discovery waits, where this binary is; and the child
# process with a piped stdout that tests and benchmarks start.
find_package(spdlog REQUIRED)
add_library(unthrottle_common STATIC
  actor_step_tally.cc
  child_process.cc
  curve_csv.cc
  discovery_wait.cc
  durable_file.cc
  json_text.cc
  role_name.cc
  run_config.cc
  run_participant.cc
  run_protocol.cc
  seeding.cc
  this_binary.cc
  time_text.cc)
target_link_libraries(unthrottle_common PUBLIC unthrottle_messages unthrottle_wire spdlog::spdlog)

# The shared body of the role executables' mains.
add_library(unthrottle_role_main STATIC role_main.cc)
target_link_libraries(unthrottle_role_main PUBLIC unthrottle_common CLI11::CLI11)
