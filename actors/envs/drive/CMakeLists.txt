# The "drive" environment (README.md beside this file): its own library, so that the actor
# library links it without globbing these sources. It uses actors/env.h as a header only.
find_package(ZLIB REQUIRED)

file(GLOB UNTHROTTLE_ENV_DRIVE_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/*.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/map/*.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/vehicle/*.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/traffic/*.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/sensors/*.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/expert/*.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/render/*.cc)
list(FILTER UNTHROTTLE_ENV_DRIVE_SOURCES EXCLUDE REGEX "_main\\.cc$")

add_library(unthrottle_env_drive STATIC ${UNTHROTTLE_ENV_DRIVE_SOURCES})
target_include_directories(unthrottle_env_drive PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(unthrottle_env_drive PUBLIC unthrottle_common unthrottle_messages
                      Eigen3::Eigen ZLIB::ZLIB)


# Top-down pictures of a scenario and an episode (README.md, "Looking at an episode"). A tool
# on top of the layers: it reads learner checkpoints with the learner's own reader.
add_executable(unthrottle-drive-render ${CMAKE_CURRENT_SOURCE_DIR}/render/render_main.cc)
target_link_libraries(unthrottle-drive-render PRIVATE unthrottle_actors unthrottle_learner_model
                      CLI11::CLI11)
