# Fuzz targets for every parser of outside input (README.md here). Every build compiles them
# and replays their corpus with deterministic mutations as a test (fuzz_corpus_tests);
# UNTHROTTLE_FUZZ=ON (clang) adds one libFuzzer executable per target, fuzz_<name>.
find_package(zstd REQUIRED)

# The learner's batch checks come as their source file: linking unthrottle_learner would
# bring LibTorch into every fuzz executable for two functions that do not use it.
add_library(unthrottle_fuzz_targets STATIC
  targets.cc
  replay_fixture.cc
  envelope_fuzz.cc
  transition_batch_fuzz.cc
  sample_requests_fuzz.cc
  sample_batch_fuzz.cc
  policy_weights_fuzz.cc
  eval_snapshot_fuzz.cc
  messages_fuzz.cc
  run_config_fuzz.cc
  replay_snapshot_fuzz.cc
  ${CMAKE_SOURCE_DIR}/learner/batch.cc)
target_link_libraries(unthrottle_fuzz_targets PUBLIC
  unthrottle_replay unthrottle_actors unthrottle_evaluator unthrottle_wire unthrottle_common
  unthrottle_replay_snapshot_header zstd::libzstd_shared)

add_executable(fuzz_corpus_tests corpus_replay_test.cc mutator.cc)
target_link_libraries(fuzz_corpus_tests PRIVATE unthrottle_fuzz_targets GTest::gtest_main)
target_compile_definitions(fuzz_corpus_tests PRIVATE
  FUZZ_CORPUS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/corpus"
  FUZZ_FAILURES_DIR="${CMAKE_CURRENT_BINARY_DIR}/failures")
gtest_discover_tests(fuzz_corpus_tests PROPERTIES LABELS fuzz)

# Writes the seed corpus from the real components (tests/fuzz/README.md).
add_executable(fuzz_make_corpus make_corpus.cc)
target_link_libraries(fuzz_make_corpus PRIVATE unthrottle_fuzz_targets)

# Hostile messages over DDS against the real replay service.
add_executable(fuzz_hostile_input_tests hostile_input_test.cc)
target_link_libraries(fuzz_hostile_input_tests PRIVATE unthrottle_replay GTest::gtest_main)
gtest_discover_tests(fuzz_hostile_input_tests)

if(UNTHROTTLE_FUZZ)
  foreach(target envelope transition_batch sample_requests sample_batch policy_weights
                 eval_snapshot messages run_config replay_snapshot)
    add_executable(fuzz_${target} libfuzzer_main.cc)
    target_link_libraries(fuzz_${target} PRIVATE unthrottle_fuzz_targets)
    target_compile_definitions(fuzz_${target} PRIVATE FUZZ_TARGET_NAME="${target}")
    target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  endforeach()
endif()
