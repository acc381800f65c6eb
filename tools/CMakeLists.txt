# On top of everything: the front-end command, monitoring, calibration, reports, benchmarks.
foreach(part study bench monitor cli)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt)
    add_subdirectory(${part})
  endif()
endforeach()
