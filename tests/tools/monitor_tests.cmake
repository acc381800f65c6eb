# The monitor (tools/monitor), included from tests/tools/CMakeLists.txt.

# Aggregation, rendering, JSON lines, run folders and the wire's observer readers: seconds.
add_executable(monitor_test
  monitor_discovery_test.cc
  monitor_observer_test.cc
  monitor_state_test.cc)
target_link_libraries(monitor_test PRIVATE unthrottle_monitor unthrottle_wire_test_support
                      GTest::gtest_main)
gtest_discover_tests(monitor_test)

# Against real runs, embedded and process mode (the role executables beside the test).
add_executable(monitor_run_test monitor_run_test.cc)
target_link_libraries(monitor_run_test PRIVATE unthrottle_monitor unthrottle_deploy
                      GTest::gtest_main)
add_dependencies(monitor_run_test unthrottle-actor unthrottle-replay unthrottle-learner
                 unthrottle-evaluator)
gtest_discover_tests(monitor_run_test PROPERTIES TIMEOUT 300)
