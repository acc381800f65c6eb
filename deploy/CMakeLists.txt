# The launcher (one run, a sweep), the evaluator role, DDS profiles and the set-up script.
execute_process(COMMAND git -C ${CMAKE_SOURCE_DIR} rev-parse --short HEAD
                OUTPUT_VARIABLE UNTHROTTLE_GIT_COMMIT OUTPUT_STRIP_TRAILING_WHITESPACE
                ERROR_QUIET)
if(NOT UNTHROTTLE_GIT_COMMIT)
  set(UNTHROTTLE_GIT_COMMIT "unknown")
endif()

add_library(unthrottle_evaluator STATIC curve_file.cc snapshot_evaluation.cc evaluator_service.cc)
target_link_libraries(unthrottle_evaluator PUBLIC unthrottle_actors unthrottle_common)

add_executable(unthrottle-evaluator evaluator_main.cc)
target_link_libraries(unthrottle-evaluator PRIVATE unthrottle_evaluator unthrottle_role_main)

add_subdirectory(tensorboard)

add_library(unthrottle_deploy STATIC
  run_folder.cc
  launcher.cc
  embedded_host.cc
  process_host.cc
  serial_host.cc
  sweep.cc)
target_link_libraries(unthrottle_deploy PUBLIC
  unthrottle_evaluator unthrottle_actors unthrottle_replay unthrottle_learner unthrottle_common
  unthrottle_tensorboard)
target_compile_definitions(unthrottle_deploy PRIVATE
  UNTHROTTLE_VERSION="${PROJECT_VERSION}" UNTHROTTLE_GIT_COMMIT="${UNTHROTTLE_GIT_COMMIT}")
target_compile_options(unthrottle_deploy PRIVATE ${UNTHROTTLE_THREAD_SAFETY})
