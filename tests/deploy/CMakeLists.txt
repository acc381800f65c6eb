# Multi-process integration tests of whole runs through the real launcher.
add_executable(deploy_tests
  lockstep_determinism_test.cc
  free_running_test.cc
  actor_restart_test.cc)
target_link_libraries(deploy_tests PRIVATE unthrottle_deploy GTest::gtest_main)
# Process mode starts the role executables from the test's own folder (build/bin).
add_dependencies(deploy_tests unthrottle-actor unthrottle-replay unthrottle-learner
                 unthrottle-evaluator)
gtest_discover_tests(deploy_tests PROPERTIES TIMEOUT 300)

add_executable(toy_learning_test toy_learning_test.cc)
target_link_libraries(toy_learning_test PRIVATE unthrottle_cli GTest::gtest_main)
gtest_discover_tests(toy_learning_test PROPERTIES TIMEOUT 900 LABELS learning)
