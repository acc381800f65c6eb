# The actor side: Eigen policy, blame windows, the vectorised collector and the actor role
# over DDS (against a miniature replay and learner written in the test); the toy study's
# tests come from toy_tests.cmake.

add_executable(eigen_policy_test eigen_policy_test.cc)
target_link_libraries(eigen_policy_test PRIVATE unthrottle_actors GTest::gtest_main)
gtest_discover_tests(eigen_policy_test)

# The policy compiled again with Eigen's allocation check on (it aborts on a heap allocation
# while allocation is switched off), so the "no allocation per step" promise is tested. The
# check is an eigen_assert, hence NDEBUG off for this target.
add_executable(eigen_policy_alloc_test eigen_policy_alloc_test.cc
               ${CMAKE_CURRENT_SOURCE_DIR}/../../actors/policy/eigen_policy.cc)
target_compile_definitions(eigen_policy_alloc_test PRIVATE EIGEN_RUNTIME_NO_MALLOC)
target_compile_options(eigen_policy_alloc_test PRIVATE -UNDEBUG)
target_link_libraries(eigen_policy_alloc_test PRIVATE unthrottle_messages Eigen3::Eigen
                      GTest::gtest_main)
gtest_discover_tests(eigen_policy_alloc_test)

add_executable(blame_window_test blame_window_test.cc)
target_link_libraries(blame_window_test PRIVATE unthrottle_actors GTest::gtest_main)
gtest_discover_tests(blame_window_test)

add_executable(collector_test collector_test.cc)
target_link_libraries(collector_test PRIVATE unthrottle_actors GTest::gtest_main)
gtest_discover_tests(collector_test)

# The actor's protocol decisions without the wire.
add_executable(actor_core_test actor_core_test.cc)
target_link_libraries(actor_core_test PRIVATE unthrottle_actors GTest::gtest_main)
gtest_discover_tests(actor_core_test)

# The actor without the wire: reconcile, catch-up, start over, resends, suspend and finish.
add_executable(actor_test actor_test.cc)
target_link_libraries(actor_test PRIVATE unthrottle_actors GTest::gtest_main)
gtest_discover_tests(actor_test)

# The step report a restarted replay lacks, sent again (the actor core, without the wire).
add_executable(actor_core_report_test actor_core_report_test.cc)
target_link_libraries(actor_core_report_test PRIVATE unthrottle_actors GTest::gtest_main)
gtest_discover_tests(actor_core_report_test)

# The saved state's fit, resume plan and making, and the wait tally (without the wire).
add_executable(saved_state_test saved_state_test.cc wait_tally_test.cc)
target_link_libraries(saved_state_test PRIVATE unthrottle_actors GTest::gtest_main)
gtest_discover_tests(saved_state_test)

add_executable(actor_service_test actor_service_test.cc)
target_link_libraries(actor_service_test PRIVATE unthrottle_actors GTest::gtest_main)
gtest_discover_tests(actor_service_test)

include(${CMAKE_CURRENT_SOURCE_DIR}/toy_tests.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/outside_envs_tests.cmake)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/drive/CMakeLists.txt)
  add_subdirectory(drive)
endif()
