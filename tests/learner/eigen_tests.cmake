# The Eigen backend (learner/eigen/): its products, its parity with the LibTorch backend (one
# update, 1,000 updates, checkpoints both ways, diagnostics) and its allocation-free update.
# Included from tests/learner/CMakeLists.txt; paths relative to this file.
add_executable(unthrottle_learner_eigen_tests
  ${CMAKE_CURRENT_LIST_DIR}/eigen_checkpoint_test.cc
  ${CMAKE_CURRENT_LIST_DIR}/eigen_gemm_test.cc
  ${CMAKE_CURRENT_LIST_DIR}/eigen_parity_test.cc
  ${CMAKE_CURRENT_LIST_DIR}/eigen_threads_test.cc)
target_link_libraries(unthrottle_learner_eigen_tests PRIVATE
  unthrottle_learner Eigen3::Eigen GTest::gtest_main)
gtest_discover_tests(unthrottle_learner_eigen_tests DISCOVERY_TIMEOUT 60)

# The backend compiled again with Eigen's allocation check on (it aborts on a heap allocation
# while allocation is switched off); the check is an eigen_assert, hence NDEBUG off here.
set(UNTHROTTLE_LEARNER_DIR ${CMAKE_CURRENT_LIST_DIR}/../../learner)
add_executable(unthrottle_learner_eigen_alloc_test
  ${CMAKE_CURRENT_LIST_DIR}/eigen_alloc_test.cc
  ${UNTHROTTLE_LEARNER_DIR}/batch.cc
  ${UNTHROTTLE_LEARNER_DIR}/checkpoint_layout.cc
  ${UNTHROTTLE_LEARNER_DIR}/sac_params.cc
  ${UNTHROTTLE_LEARNER_DIR}/eigen/actor_network.cc
  ${UNTHROTTLE_LEARNER_DIR}/eigen/adam.cc
  ${UNTHROTTLE_LEARNER_DIR}/eigen/critic_pair.cc
  ${UNTHROTTLE_LEARNER_DIR}/eigen/eigen_backend.cc
  ${UNTHROTTLE_LEARNER_DIR}/eigen/gemm.cc
  ${UNTHROTTLE_LEARNER_DIR}/eigen/gemm64.cc
  ${UNTHROTTLE_LEARNER_DIR}/eigen/layout.cc
  ${UNTHROTTLE_LEARNER_DIR}/eigen/sac_step.cc
  ${UNTHROTTLE_LEARNER_DIR}/eigen/worker_pool.cc)
target_compile_definitions(unthrottle_learner_eigen_alloc_test PRIVATE EIGEN_RUNTIME_NO_MALLOC)
# GCC takes the counting operator new/delete below malloc/free for a mismatched pair.
target_compile_options(unthrottle_learner_eigen_alloc_test PRIVATE -UNDEBUG
                       -Wno-mismatched-new-delete)
target_link_libraries(unthrottle_learner_eigen_alloc_test PRIVATE
  unthrottle_common Eigen3::Eigen GTest::gtest_main)
gtest_discover_tests(unthrottle_learner_eigen_alloc_test DISCOVERY_TIMEOUT 60)
