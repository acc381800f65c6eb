# The studies' analysis (tools/study): arms, curves, run metrics, paired statistics, study
# description, report and figures.
add_executable(study_test
  study_arms_test.cc
  study_calibration_test.cc
  study_curves_test.cc
  study_paired_stats_test.cc
  study_report_test.cc
  study_run_metrics_test.cc
  study_drive_plan_test.cc
  study_spec_test.cc)
target_link_libraries(study_test PRIVATE unthrottle_study GTest::gtest_main)
gtest_discover_tests(study_test)

# The study command end to end, through the `unthrottle` executable beside the test.
add_executable(study_command_test study_command_test.cc)
target_link_libraries(study_command_test PRIVATE unthrottle_common GTest::gtest_main)
add_dependencies(study_command_test unthrottle unthrottle-actor unthrottle-replay
                 unthrottle-learner unthrottle-evaluator)
gtest_discover_tests(study_command_test PROPERTIES TIMEOUT 600)

# The learner threads each run of a study gets (--jobs, sac.num_threads), from its run_info.txt.
add_executable(sweep_learner_threads_test sweep_learner_threads_test.cc)
target_link_libraries(sweep_learner_threads_test PRIVATE unthrottle_common GTest::gtest_main)
add_dependencies(sweep_learner_threads_test unthrottle)
gtest_discover_tests(sweep_learner_threads_test PROPERTIES TIMEOUT 600)

# The driving study end to end (the `unthrottle` executable beside the test) and a lockstep
# "drive" run through the launcher.
add_executable(drive_study_test drive_study_test.cc)
target_link_libraries(drive_study_test PRIVATE unthrottle_study unthrottle_deploy GTest::gtest_main)
target_compile_definitions(drive_study_test PRIVATE
  UNTHROTTLE_SHIPPED_WARM_DIR="${PROJECT_SOURCE_DIR}/data/drive_warm")
add_dependencies(drive_study_test unthrottle unthrottle-actor unthrottle-replay
                 unthrottle-learner unthrottle-evaluator)
gtest_discover_tests(drive_study_test PROPERTIES TIMEOUT 600)

# Blame on "drive" end to end: a full-throttle policy's failures through actor, replay and
# the gated learner, embedded.
add_executable(drive_blame_test drive_blame_test.cc)
target_link_libraries(drive_blame_test PRIVATE unthrottle_study unthrottle_deploy GTest::gtest_main)
gtest_discover_tests(drive_blame_test PROPERTIES TIMEOUT 300)

# The monitor (tools/monitor) against real runs.
include(${CMAKE_CURRENT_SOURCE_DIR}/monitor_tests.cmake)
