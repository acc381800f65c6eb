# The replay role: table, sampler, rate limiter, snapshots, and the service over the wire.
find_package(zstd REQUIRED)

# The snapshot header, included as "replay/snapshot_header.pb.h".
set(REPLAY_PROTO_OUT ${CMAKE_CURRENT_BINARY_DIR}/gen)
get_filename_component(REPLAY_PROTO_ROOT ${CMAKE_CURRENT_SOURCE_DIR} DIRECTORY)
file(MAKE_DIRECTORY ${REPLAY_PROTO_OUT}/replay)
add_custom_command(
  OUTPUT ${REPLAY_PROTO_OUT}/replay/snapshot_header.pb.cc ${REPLAY_PROTO_OUT}/replay/snapshot_header.pb.h
  COMMAND protobuf::protoc --proto_path=${REPLAY_PROTO_ROOT} --cpp_out=${REPLAY_PROTO_OUT}
          ${CMAKE_CURRENT_SOURCE_DIR}/snapshot_header.proto
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/snapshot_header.proto protobuf::protoc
  COMMENT "Generating the replay snapshot header")
add_library(unthrottle_replay_snapshot_header STATIC ${REPLAY_PROTO_OUT}/replay/snapshot_header.pb.cc)
target_include_directories(unthrottle_replay_snapshot_header PUBLIC ${REPLAY_PROTO_OUT})
target_link_libraries(unthrottle_replay_snapshot_header PUBLIC protobuf::libprotobuf)
target_compile_options(unthrottle_replay_snapshot_header PRIVATE -w)

add_library(unthrottle_replay STATIC
  batch_validation.cc
  rate_limiter.cc
  replay_core.cc
  replay_service.cc
  snapshot.cc
  table.cc)
target_link_libraries(unthrottle_replay
  PUBLIC unthrottle_common unthrottle_messages unthrottle_wire
  PRIVATE unthrottle_replay_snapshot_header zstd::libzstd_shared)

add_executable(unthrottle-replay main.cc)
target_link_libraries(unthrottle-replay PRIVATE unthrottle_replay unthrottle_role_main)
