#pragma once
// The LibTorch backend: the reference implementation of the learner, written to be read
// against docs/ALGORITHM.md (networks in networks.h, the gradient step in sac_step.h).
// This header names no LibTorch type, so including it costs nothing.
//
// It is built twice: as objects that tests link directly, and as the module
// libunthrottle_torch_backend.so that MakeLearnerBackend (backend.h) loads on first use, so
// that a binary running the Eigen backend never loads LibTorch (learner/CMakeLists.txt).

#include <cstdint>
#include <memory>

#include "learner/backend.h"

namespace unthrottle::learner {

// Sets LibTorch's intra-op threads and OpenBLAS's threads to params.num_threads (both are
// process-wide). Initialisation and noise generators are seeded from `run_seed`.
std::unique_ptr<LearnerBackend> MakeTorchBackend(const SacParams& params, uint64_t run_seed);

// The module's entry point, found with dlsym: MakeTorchBackend with the result released to
// the caller, who owns it.
using TorchBackendEntry = LearnerBackend* (*)(const SacParams& params, uint64_t run_seed);
inline constexpr char kTorchBackendEntry[] = "unthrottle_make_torch_backend";

}  // namespace unthrottle::learner

extern "C" unthrottle::learner::LearnerBackend* unthrottle_make_torch_backend(
    const unthrottle::learner::SacParams& params, uint64_t run_seed);
