# The actor role: environments, the Eigen acting policy, blame windows and the vectorised
# actor service. No LibTorch here: actors run the policy in Eigen (ARCHITECTURE.md).
#
# Sources are globbed so that a new environment (envs/<family>/*.cc) joins the library
# without touching this file; main.cc is the executable's own.
file(GLOB UNTHROTTLE_ACTORS_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/*.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/policy/*.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/envs/*/*.cc)
list(REMOVE_ITEM UNTHROTTLE_ACTORS_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/main.cc)
add_library(unthrottle_actors STATIC ${UNTHROTTLE_ACTORS_SOURCES})
target_link_libraries(unthrottle_actors PUBLIC unthrottle_common unthrottle_wire Eigen3::Eigen)

add_executable(unthrottle-actor main.cc)
target_link_libraries(unthrottle-actor PRIVATE unthrottle_actors unthrottle_role_main)
