# What the roles share that is not the wire: the run configuration, the run protocol, role names,
# the discovery waits, the actors' step count.
add_executable(common_tests actor_step_tally_test.cc curve_csv_test.cc discovery_wait_test.cc interval_tally_test.cc outbox_test.cc role_name_test.cc run_config_test.cc run_protocol_test.cc)
target_link_libraries(common_tests PRIVATE unthrottle_common GTest::gmock GTest::gtest_main)
gtest_discover_tests(common_tests)
