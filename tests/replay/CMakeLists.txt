# Unit tests of the replay's pieces (no DDS) and of the service over DDS.
add_executable(replay_unit_tests
  batch_validation_test.cc
  rate_limiter_test.cc
  replay_core_test.cc
  snapshot_test.cc
  table_test.cc)
target_link_libraries(replay_unit_tests PRIVATE unthrottle_replay GTest::gmock GTest::gtest_main)
gtest_discover_tests(replay_unit_tests)

add_executable(replay_service_tests replay_service_test.cc replay_process_test.cc)
target_link_libraries(replay_service_tests PRIVATE unthrottle_replay GTest::gtest_main)
target_compile_definitions(replay_service_tests PRIVATE
  REPLAY_EXECUTABLE="$<TARGET_FILE:unthrottle-replay>")
add_dependencies(replay_service_tests unthrottle-replay)
gtest_discover_tests(replay_service_tests)
