# Pendulum-v1 and the Python bridge (actors/envs/pendulum, actors/envs/python); included from
# tests/actors/CMakeLists.txt. The bridge's tests serve the Python environments of
# bridge_envs/ from the source tree.
add_executable(outside_envs_test
  ${CMAKE_CURRENT_LIST_DIR}/pendulum_env_test.cc
  ${CMAKE_CURRENT_LIST_DIR}/bridge_env_test.cc)
target_link_libraries(outside_envs_test PRIVATE unthrottle_actors GTest::gtest_main GTest::gmock)
target_compile_definitions(outside_envs_test PRIVATE
  UNTHROTTLE_BRIDGE_TEST_ENVS="${CMAKE_CURRENT_LIST_DIR}/bridge_envs"
  UNTHROTTLE_BRIDGE_METADRIVE_CONFIG="${CMAKE_SOURCE_DIR}/actors/envs/python/metadrive.txtpb")
gtest_discover_tests(outside_envs_test)

# Whole runs on a Python environment through the real launcher and the `unthrottle` command.
add_executable(bridge_run_test ${CMAKE_CURRENT_LIST_DIR}/bridge_run_test.cc)
target_link_libraries(bridge_run_test PRIVATE unthrottle_deploy GTest::gtest_main GTest::gmock)
target_compile_definitions(bridge_run_test PRIVATE
  UNTHROTTLE_BRIDGE_TEST_ENVS="${CMAKE_CURRENT_LIST_DIR}/bridge_envs")
add_dependencies(bridge_run_test unthrottle unthrottle-actor unthrottle-replay unthrottle-learner
                 unthrottle-evaluator)
gtest_discover_tests(bridge_run_test PROPERTIES TIMEOUT 300)

# SAC learns Pendulum-v1 (tests/deploy/CMakeLists.txt labels its toy test the same way).
add_executable(pendulum_learning_test ${CMAKE_CURRENT_LIST_DIR}/pendulum_learning_test.cc)
target_link_libraries(pendulum_learning_test PRIVATE unthrottle_deploy GTest::gtest_main)
gtest_discover_tests(pendulum_learning_test PROPERTIES TIMEOUT 900 LABELS learning)
