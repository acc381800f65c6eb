# The learner role: SAC with the tanh-Jacobian bypass behind a backend interface (LibTorch and
# Eigen), checkpoints, the learner service and its main. Only the files under torch/ include
# LibTorch.

# What every backend shares: batches, parameters, checkpoints and their layout, diagnostics.
add_library(unthrottle_learner_model STATIC
  batch.cc
  checkpoint_layout.cc
  blas_info.cc
  checkpoint_file.cc
  diagnostics.cc
  sac_params.cc)
target_link_libraries(unthrottle_learner_model PUBLIC unthrottle_common ${CMAKE_DL_LIBS})

# The LibTorch backend is a module that MakeLearnerBackend loads only when sac.backend is
# "torch" (backend_factory.cc): linked into a binary, LibTorch's operator registry costs
# about a second of CPU at the start of every process, whichever backend it runs. Tests that
# reach into the backend's internals link its objects directly.
add_library(unthrottle_torch_backend_objects OBJECT
  torch/networks.cc
  torch/sac_step.cc
  torch/torch_backend.cc)
target_link_libraries(unthrottle_torch_backend_objects PUBLIC unthrottle_learner_model
  ${TORCH_LIBRARIES})
add_library(unthrottle_torch_backend MODULE)
target_link_libraries(unthrottle_torch_backend PRIVATE unthrottle_torch_backend_objects)

add_library(unthrottle_learner STATIC
  backend_factory.cc
  control_channel.cc
  eval_channel.cc
  learner_core.cc
  learner_service.cc
  learner_stats.cc
  replay_watch.cc
  run_backend.cc
  train_step.cc
  eigen/actor_network.cc
  eigen/adam.cc
  eigen/critic_pair.cc
  eigen/eigen_backend.cc
  eigen/gemm.cc
  eigen/gemm64.cc
  eigen/layout.cc
  eigen/sac_step.cc
  eigen/worker_pool.cc)
target_link_libraries(unthrottle_learner PUBLIC unthrottle_learner_model)
# The Eigen backend (eigen/); its header names no Eigen type.
target_link_libraries(unthrottle_learner PRIVATE Eigen3::Eigen)
# Every binary that can make a backend can load the module: it is built with them, and the
# path it was built at is the last place backend_factory.cc looks.
add_dependencies(unthrottle_learner unthrottle_torch_backend)
target_compile_definitions(unthrottle_learner PRIVATE
  UNTHROTTLE_TORCH_BACKEND_MODULE="$<TARGET_FILE:unthrottle_torch_backend>"
  UNTHROTTLE_TORCH_BACKEND_FILE="$<TARGET_FILE_NAME:unthrottle_torch_backend>")

add_executable(unthrottle-learner main.cc)
target_link_libraries(unthrottle-learner PRIVATE unthrottle_learner unthrottle_role_main)
