# The bottom layer: message schemas, the DDS envelope and the typed publish/subscribe API.

# Protobuf messages, generated with import paths relative to proto/ so that generated
# headers are included as "unthrottle/messages.pb.h".
set(UNTHROTTLE_PROTOS
  ${CMAKE_CURRENT_SOURCE_DIR}/unthrottle/config.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/unthrottle/messages.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/unthrottle/checkpoint.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/unthrottle/bridge.proto)
set(PROTO_OUT ${CMAKE_CURRENT_BINARY_DIR}/gen)
file(MAKE_DIRECTORY ${PROTO_OUT}/unthrottle)
set(PROTO_SRCS)
set(PROTO_HDRS)
foreach(proto ${UNTHROTTLE_PROTOS})
  get_filename_component(name ${proto} NAME_WE)
  list(APPEND PROTO_SRCS ${PROTO_OUT}/unthrottle/${name}.pb.cc)
  list(APPEND PROTO_HDRS ${PROTO_OUT}/unthrottle/${name}.pb.h)
endforeach()
add_custom_command(
  OUTPUT ${PROTO_SRCS} ${PROTO_HDRS}
  COMMAND protobuf::protoc --proto_path=${CMAKE_CURRENT_SOURCE_DIR} --cpp_out=${PROTO_OUT}
          ${UNTHROTTLE_PROTOS}
  DEPENDS ${UNTHROTTLE_PROTOS} protobuf::protoc
  COMMENT "Generating protobuf messages")
# Shared, so that the LibTorch backend module (learner/CMakeLists.txt) and the binary that
# loads it register these descriptors once, in one protobuf pool.
add_library(unthrottle_messages SHARED ${PROTO_SRCS})
target_include_directories(unthrottle_messages PUBLIC ${PROTO_OUT})
target_link_libraries(unthrottle_messages PUBLIC protobuf::libprotobuf)
target_compile_options(unthrottle_messages PRIVATE -w)

# The DDS envelope type, compiled by Cyclone's idlc. idlc_generate makes an INTERFACE library
# whose sources compile into whatever links it: only unthrottle_wire does (privately), and
# the generated header's folder is published so that tests can build envelopes by hand.
idlc_generate(TARGET unthrottle_envelope_idl FILES ${CMAKE_CURRENT_SOURCE_DIR}/envelope.idl)

add_library(unthrottle_wire STATIC
  wire/bus_endpoint.cc
  wire/dds_endpoint.cc
  wire/domain_config.cc
  wire/envelope_cdr.cc
  wire/hop_times.cc
  wire/in_process_bus.cc
  wire/participant.cc
  wire/qos.cc
  wire/raw_endpoint.cc
  wire/waitset.cc)
target_link_libraries(unthrottle_wire
  PUBLIC unthrottle_messages CycloneDDS::ddsc Threads::Threads
  PRIVATE unthrottle_envelope_idl)
target_include_directories(unthrottle_wire PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
target_compile_definitions(unthrottle_wire PRIVATE
  UNTHROTTLE_DDS_PROFILE_DIR="${CMAKE_SOURCE_DIR}/deploy/dds")
target_compile_options(unthrottle_wire PRIVATE ${UNTHROTTLE_THREAD_SAFETY})
