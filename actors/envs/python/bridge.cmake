# The Python bridge (python_env.h): its server script runs from the source tree and imports
# the bridge's messages from a module that protoc generates into the build tree. Included
# from actors/CMakeLists.txt, after unthrottle_actors is defined.
set(UNTHROTTLE_BRIDGE_PYTHON_DIR ${CMAKE_BINARY_DIR}/python)
set(UNTHROTTLE_BRIDGE_PB2 ${UNTHROTTLE_BRIDGE_PYTHON_DIR}/unthrottle/bridge_pb2.py)
add_custom_command(
  OUTPUT ${UNTHROTTLE_BRIDGE_PB2}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${UNTHROTTLE_BRIDGE_PYTHON_DIR}
  COMMAND protobuf::protoc --proto_path=${CMAKE_SOURCE_DIR}/proto
          --python_out=${UNTHROTTLE_BRIDGE_PYTHON_DIR}
          ${CMAKE_SOURCE_DIR}/proto/unthrottle/bridge.proto
  DEPENDS ${CMAKE_SOURCE_DIR}/proto/unthrottle/bridge.proto protobuf::protoc
  COMMENT "Generating the Python bridge's messages")
add_custom_target(unthrottle_bridge_python DEPENDS ${UNTHROTTLE_BRIDGE_PB2})
add_dependencies(unthrottle_actors unthrottle_bridge_python)
set_source_files_properties(${CMAKE_CURRENT_LIST_DIR}/python_env.cc PROPERTIES
  COMPILE_DEFINITIONS
  "UNTHROTTLE_BRIDGE_SERVER=\"${CMAKE_CURRENT_LIST_DIR}/bridge_server.py\";UNTHROTTLE_BRIDGE_PYTHON_DIR=\"${UNTHROTTLE_BRIDGE_PYTHON_DIR}\"")
