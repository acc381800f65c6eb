# Learner tests: the backend through its interface (run for every backend), the bypass term
# and a plain-SAC reference in LibTorch, checkpoints, batches and diagnostics.
add_executable(unthrottle_learner_tests
  backend_test.cc
  batch_test.cc
  bypass_term_test.cc
  checkpoint_test.cc
  diagnostics_test.cc
  sac_step_reference_test.cc)
target_link_libraries(unthrottle_learner_tests PRIVATE unthrottle_learner
  unthrottle_torch_backend_objects GTest::gtest_main)
gtest_discover_tests(unthrottle_learner_tests DISCOVERY_TIMEOUT 60)

# Needs the actors' Eigen policy (actors/policy/eigen_policy.cc).
if(TARGET unthrottle_actors)
  add_executable(unthrottle_learner_parity_tests policy_export_parity_test.cc)
  target_link_libraries(unthrottle_learner_parity_tests PRIVATE
    unthrottle_learner unthrottle_torch_backend_objects unthrottle_actors GTest::gtest_main)
  gtest_discover_tests(unthrottle_learner_parity_tests DISCOVERY_TIMEOUT 60)
endif()

# The learner's decisions without the wire.
add_executable(unthrottle_learner_core_tests learner_core_test.cc)
target_link_libraries(unthrottle_learner_core_tests PRIVATE unthrottle_learner GTest::gtest_main)
gtest_discover_tests(unthrottle_learner_core_tests)

# The step on each index's batch (train or reject), shared by the learner role and serial mode.
add_executable(unthrottle_learner_train_step_tests train_step_test.cc)
target_link_libraries(unthrottle_learner_train_step_tests PRIVATE unthrottle_learner
  GTest::gtest_main)
gtest_discover_tests(unthrottle_learner_train_step_tests)

# The learner's stats without the wire: when due, and what the loop adds to the trainer's.
add_executable(unthrottle_learner_stats_tests learner_stats_test.cc)
target_link_libraries(unthrottle_learner_stats_tests PRIVATE unthrottle_learner GTest::gtest_main)
gtest_discover_tests(unthrottle_learner_stats_tests)

# The learner's side of the evaluator over DDS against the test playing the evaluator.
add_executable(unthrottle_learner_eval_channel_tests eval_channel_test.cc)
target_link_libraries(unthrottle_learner_eval_channel_tests PRIVATE unthrottle_learner
  unthrottle_wire_test_support GTest::gtest_main)
gtest_discover_tests(unthrottle_learner_eval_channel_tests DISCOVERY_TIMEOUT 60)

# The learner's side of `control` and its watch on the replay's heartbeat over DDS, against
# the test playing the other roles.
add_executable(unthrottle_learner_control_tests control_channel_test.cc replay_watch_test.cc)
target_link_libraries(unthrottle_learner_control_tests PRIVATE unthrottle_learner
  unthrottle_wire_test_support GTest::gtest_main)
gtest_discover_tests(unthrottle_learner_control_tests DISCOVERY_TIMEOUT 60)

# The learner role over DDS against the test playing its counterparts.
add_executable(unthrottle_learner_service_tests learner_service_test.cc)
target_link_libraries(unthrottle_learner_service_tests PRIVATE unthrottle_learner
  unthrottle_wire_test_support GTest::gtest_main)
gtest_discover_tests(unthrottle_learner_service_tests DISCOVERY_TIMEOUT 60)

include(${CMAKE_CURRENT_SOURCE_DIR}/eigen_tests.cmake)

# Loading the LibTorch backend's module; links no LibTorch itself.
add_executable(unthrottle_learner_module_tests backend_module_test.cc)
target_link_libraries(unthrottle_learner_module_tests PRIVATE unthrottle_learner GTest::gtest_main)
gtest_discover_tests(unthrottle_learner_module_tests)
