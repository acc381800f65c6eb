# The learner role: SAC with the tanh-Jacobian bypass behind a backend interface (LibTorch now),
# checkpoints, the learner service and its main. Only the files under torch/ include LibTorch.
add_library(unthrottle_learner STATIC
  backend_factory.cc
  batch.cc
  blas_info.cc
  checkpoint_file.cc
  diagnostics.cc
  learner_service.cc
  sac_params.cc
  torch/networks.cc
  torch/sac_step.cc
  torch/torch_backend.cc)
target_link_libraries(unthrottle_learner PUBLIC unthrottle_common ${TORCH_LIBRARIES} ${CMAKE_DL_LIBS})

add_executable(unthrottle-learner main.cc)
target_link_libraries(unthrottle-learner PRIVATE unthrottle_learner unthrottle_role_main)
