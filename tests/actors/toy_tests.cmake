# The toy study's environment, reference controller and evaluation; included from
# tests/actors/CMakeLists.txt.
add_executable(toy_actors_test
  ${CMAKE_CURRENT_LIST_DIR}/toy_double_integrator_test.cc
  ${CMAKE_CURRENT_LIST_DIR}/toy_evaluation_test.cc
  ${CMAKE_CURRENT_LIST_DIR}/toy_reference_controller_test.cc)
target_link_libraries(toy_actors_test PRIVATE unthrottle_actors GTest::gtest_main)
gtest_discover_tests(toy_actors_test)
