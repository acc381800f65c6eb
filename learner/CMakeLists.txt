# The learner role: SAC with the tanh-Jacobian bypass behind a backend interface (LibTorch and
# Eigen), checkpoints, the learner service and its main. Only the files under torch/ include
# LibTorch.
add_library(unthrottle_learner STATIC
  backend_factory.cc
  batch.cc
  checkpoint_layout.cc
  blas_info.cc
  checkpoint_file.cc
  diagnostics.cc
  learner_core.cc
  learner_service.cc
  run_backend.cc
  sac_params.cc
  eigen/actor_network.cc
  eigen/adam.cc
  eigen/critic_pair.cc
  eigen/eigen_backend.cc
  eigen/gemm.cc
  eigen/gemm64.cc
  eigen/layout.cc
  eigen/sac_step.cc
  eigen/worker_pool.cc
  torch/networks.cc
  torch/sac_step.cc
  torch/torch_backend.cc)
target_link_libraries(unthrottle_learner PUBLIC unthrottle_common ${TORCH_LIBRARIES} ${CMAKE_DL_LIBS})
# The Eigen backend (eigen/); its header names no Eigen type.
target_link_libraries(unthrottle_learner PRIVATE Eigen3::Eigen)

add_executable(unthrottle-learner main.cc)
target_link_libraries(unthrottle-learner PRIVATE unthrottle_learner unthrottle_role_main)
