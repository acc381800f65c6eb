# Two hosts in one machine (network namespaces and a veth pair, root only; the tests skip
# otherwise): a whole run across them, and what the DDS profiles put on the wire.
add_library(unthrottle_multihost_test_support STATIC test_network.cc packet_capture.cc)
target_link_libraries(unthrottle_multihost_test_support PUBLIC unthrottle_common Threads::Threads)

add_executable(multihost_peer multihost_peer.cc)
target_link_libraries(multihost_peer PRIVATE unthrottle_common unthrottle_wire)

add_executable(multihost_tests multihost_run_test.cc wire_capture_test.cc)
target_link_libraries(multihost_tests PRIVATE
  unthrottle_multihost_test_support unthrottle_deploy GTest::gtest_main)
target_compile_definitions(multihost_tests PRIVATE
  ROLE_BIN_DIR="$<TARGET_FILE_DIR:unthrottle-replay>"
  MULTIHOST_PEER="$<TARGET_FILE:multihost_peer>"
  MAKE_TEST_PKI="${CMAKE_SOURCE_DIR}/deploy/dds/make_test_pki.sh")
add_dependencies(multihost_tests multihost_peer unthrottle-actor unthrottle-replay
                 unthrottle-learner unthrottle-evaluator)
gtest_discover_tests(multihost_tests PROPERTIES TIMEOUT 240 LABELS multihost)
