# The toy study's analysis: curves CSV, per-run metrics, paired statistics, calibration
# table, report and figures. No LibTorch and no DDS of its own.
find_package(fmt REQUIRED)

# study.proto, generated with tools/study/ as the import root, so the header is included as
# "tools/study/study.pb.h".
set(STUDY_PROTO_OUT ${CMAKE_CURRENT_BINARY_DIR}/gen)
file(MAKE_DIRECTORY ${STUDY_PROTO_OUT}/tools/study)
foreach(STUDY_PROTO study drive_study)
  add_custom_command(
    OUTPUT ${STUDY_PROTO_OUT}/tools/study/${STUDY_PROTO}.pb.cc
           ${STUDY_PROTO_OUT}/tools/study/${STUDY_PROTO}.pb.h
    COMMAND protobuf::protoc --proto_path=${CMAKE_CURRENT_SOURCE_DIR}
            --cpp_out=${STUDY_PROTO_OUT}/tools/study ${CMAKE_CURRENT_SOURCE_DIR}/${STUDY_PROTO}.proto
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${STUDY_PROTO}.proto protobuf::protoc
    COMMENT "Generating the ${STUDY_PROTO} description message")
endforeach()

add_library(unthrottle_study STATIC
  ${STUDY_PROTO_OUT}/tools/study/study.pb.cc
  ${STUDY_PROTO_OUT}/tools/study/drive_study.pb.cc
  arms.cc
  calibration.cc
  csv.cc
  curves.cc
  drive_curves.cc
  drive_plan.cc
  drive_report.cc
  figures.cc
  paired_stats.cc
  report.cc
  run_metrics.cc
  series.cc
  study_spec.cc
  text_file.cc
  text_proto.cc
  training_stats.cc)
target_include_directories(unthrottle_study PUBLIC ${STUDY_PROTO_OUT})
target_link_libraries(unthrottle_study PUBLIC unthrottle_actors unthrottle_messages
                      protobuf::libprotobuf fmt::fmt)
# figures.cc runs the plot scripts from the source tree.
cmake_path(SET UNTHROTTLE_FIGURES_DIR NORMALIZE ${CMAKE_CURRENT_SOURCE_DIR}/../figures)
set_source_files_properties(figures.cc PROPERTIES COMPILE_DEFINITIONS
  UNTHROTTLE_FIGURES_DIR="${UNTHROTTLE_FIGURES_DIR}")
