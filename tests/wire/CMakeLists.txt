# The wire layer: participants and domains, QoS, typed pub/sub (on DDS and in-process),
# rejection and gap counting, run isolation, and two-process exchanges through the wire_peer
# helper.
add_library(unthrottle_wire_test_support STATIC fixtures.cc)
target_link_libraries(unthrottle_wire_test_support PUBLIC unthrottle_wire)

add_executable(wire_peer wire_peer.cc)
target_link_libraries(wire_peer PRIVATE unthrottle_wire_test_support)

add_executable(wire_tests
  domain_config_test.cc
  envelope_cdr_test.cc
  hop_times_test.cc
  in_process_test.cc
  participant_test.cc
  pubsub_test.cc
  rejection_test.cc
  isolation_test.cc
  two_process_test.cc
  secure_test.cc)
target_link_libraries(wire_tests PRIVATE unthrottle_wire_test_support unthrottle_common
                      GTest::gtest_main)
target_compile_definitions(wire_tests PRIVATE
  WIRE_PEER_PATH="$<TARGET_FILE:wire_peer>"
  MAKE_TEST_PKI="${CMAKE_SOURCE_DIR}/deploy/dds/make_test_pki.sh")
add_dependencies(wire_tests wire_peer)
gtest_discover_tests(wire_tests)
