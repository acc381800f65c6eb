# What two roles share that is not the wire: configuration, seeding, logging, role context.
find_package(spdlog REQUIRED)
add_library(unthrottle_common STATIC
  run_config.cc
  seeding.cc)
target_link_libraries(unthrottle_common PUBLIC unthrottle_messages unthrottle_wire spdlog::spdlog)
