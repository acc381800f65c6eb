# The toy study's analysis (tools/study): curves, run metrics, paired statistics, study
# description, report and figures.
add_executable(study_test
  study_curves_test.cc
  study_paired_stats_test.cc
  study_report_test.cc
  study_run_metrics_test.cc
  study_spec_test.cc)
target_link_libraries(study_test PRIVATE unthrottle_study GTest::gtest_main)
gtest_discover_tests(study_test)
