# Tests mirror the folders; each area adds its own executables with gtest_discover_tests.
include(GoogleTest)
foreach(area wire common actors replay learner deploy tools)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/CMakeLists.txt)
    add_subdirectory(${area})
  endif()
endforeach()
