# Tests mirror the folders; each area adds its own executables with gtest_discover_tests.
include(GoogleTest)
# Test lists are read when ctest runs, not at build time: listing a LibTorch-linked binary
# can take longer than the default 5 s on a loaded 2-core machine, and a build must not fail
# because the machine was busy. Every area's gtest_discover_tests gets the longer timeout.
set(CMAKE_GTEST_DISCOVER_TESTS_DISCOVERY_MODE PRE_TEST)
function(gtest_discover_tests target)
  _gtest_discover_tests(${target} DISCOVERY_TIMEOUT 120 ${ARGN})
endfunction()
foreach(area wire common actors replay learner deploy tools fuzz multihost)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/CMakeLists.txt)
    add_subdirectory(${area})
  endif()
endforeach()
