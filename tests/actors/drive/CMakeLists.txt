# The "drive" environment (actors/envs/drive): map generation, dynamics calibration,
# observation layout, termination flags, traffic, the MetaDrive PPO expert and rendering.
set(DRIVE_TESTS drive_map_test drive_dynamics_test drive_observation_test drive_termination_test
               drive_traffic_test drive_expert_test drive_env_test
               drive_render_test npz_reader_test)
foreach(test ${DRIVE_TESTS})
  add_executable(${test} ${test}.cc)
  target_link_libraries(${test} PRIVATE unthrottle_env_drive GTest::gtest_main)
  target_compile_definitions(${test} PRIVATE UNTHROTTLE_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  gtest_discover_tests(${test})
endforeach()

# Through MakeEnv, so this one links the actor library (which links unthrottle_env_drive).
add_executable(drive_registry_test drive_registry_test.cc)
target_link_libraries(drive_registry_test PRIVATE unthrottle_actors GTest::gtest_main)
gtest_discover_tests(drive_registry_test)

# The render tool's checkpoint policy against the learner's own export.
add_executable(drive_render_checkpoint_test drive_render_checkpoint_test.cc)
target_link_libraries(drive_render_checkpoint_test PRIVATE unthrottle_learner unthrottle_actors
                      GTest::gtest_main)
gtest_discover_tests(drive_render_checkpoint_test)
