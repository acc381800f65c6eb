# Multi-process integration tests of whole runs through the real launcher.
add_executable(deploy_tests
  lockstep_determinism_test.cc
  free_running_test.cc
  actor_restart_test.cc
  resume_test.cc
  fault_test.cc
  role_stop_test.cc
  capacity_test.cc)
# The lockstep test asks the eigen backend's step (learner/eigen/sac_step.h) whether its shape
# splits over threads.
target_link_libraries(deploy_tests PRIVATE unthrottle_deploy Eigen3::Eigen GTest::gtest_main)
# Process mode starts the role executables from the test's own folder (build/bin); the resume
# test also runs the `unthrottle` command there.
add_dependencies(deploy_tests unthrottle-actor unthrottle-replay unthrottle-learner
                 unthrottle-evaluator unthrottle)
gtest_discover_tests(deploy_tests PROPERTIES TIMEOUT 300)

# Serial mode against embedded lockstep, its one thread (it runs the `unthrottle` command),
# its refusals.
add_executable(serial_mode_tests serial_mode_test.cc)
target_link_libraries(serial_mode_tests PRIVATE unthrottle_deploy GTest::gtest_main)
add_dependencies(serial_mode_tests unthrottle)
gtest_discover_tests(serial_mode_tests PROPERTIES TIMEOUT 300)

# The pieces of resume and restart, one by one (environment, collector, actor state, resend
# log, the replay's fault handling, the curve file).
add_executable(resume_state_tests resume_state_test.cc)
target_link_libraries(resume_state_tests PRIVATE unthrottle_deploy GTest::gtest_main)
gtest_discover_tests(resume_state_tests)

# A few minutes of one process-mode run, watching each role's memory. Part of the normal
# suite; `ctest -L soak` runs it alone.
add_executable(soak_test soak_test.cc)
target_link_libraries(soak_test PRIVATE unthrottle_deploy GTest::gtest_main)
add_dependencies(soak_test unthrottle-actor unthrottle-replay unthrottle-learner
                 unthrottle-evaluator)
gtest_discover_tests(soak_test PROPERTIES TIMEOUT 600 LABELS soak)

add_executable(toy_learning_test toy_learning_test.cc)
target_link_libraries(toy_learning_test PRIVATE unthrottle_cli GTest::gtest_main)
gtest_discover_tests(toy_learning_test PROPERTIES TIMEOUT 900 LABELS learning)

# TensorBoard event files and `unthrottle plot`.
include(${CMAKE_CURRENT_SOURCE_DIR}/tensorboard_tests.cmake)

# The evaluator role over DDS, the test playing the learner and the launcher.
add_executable(evaluator_service_tests evaluator_service_test.cc)
target_link_libraries(evaluator_service_tests PRIVATE unthrottle_deploy GTest::gtest_main)
gtest_discover_tests(evaluator_service_tests PROPERTIES TIMEOUT 120)
