# The launcher (one run, a sweep), the evaluator role, DDS profiles and the set-up script.
# The commit a run's binary was built from (run_info.txt), refreshed at every build.
add_custom_target(unthrottle_git_commit
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_SOURCE_DIR}
          -DOUTPUT=${CMAKE_CURRENT_BINARY_DIR}/git_commit.h -P ${CMAKE_CURRENT_SOURCE_DIR}/git_commit.cmake
  BYPRODUCTS ${CMAKE_CURRENT_BINARY_DIR}/git_commit.h
  COMMENT "Reading the git commit")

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
target_compile_definitions(unthrottle_deploy PRIVATE UNTHROTTLE_VERSION="${PROJECT_VERSION}")
add_dependencies(unthrottle_deploy unthrottle_git_commit)
# run_folder.cc names the LibTorch version built against (a header; nothing is linked).
target_include_directories(unthrottle_deploy PRIVATE ${CMAKE_CURRENT_BINARY_DIR} ${TORCH_INCLUDE_DIRS})
target_compile_options(unthrottle_deploy PRIVATE ${UNTHROTTLE_THREAD_SAFETY})
