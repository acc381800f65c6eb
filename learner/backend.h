#pragma once
// The learner's numerical core behind one interface: the SAC + bypass gradient step of
// docs/ALGORITHM.md, the policy export and checkpoints. Two backends implement it, selected by
// sac.backend: "torch" (LibTorch, the readable reference) and "eigen" (the fused fast path).
// Nothing here names a backend's types, and the tests run against this interface.

#include <cstdint>
#include <memory>

#include "learner/batch.h"
#include "learner/diagnostics.h"
#include "learner/sac_params.h"
#include "unthrottle/checkpoint.pb.h"
#include "unthrottle/config.pb.h"
#include "unthrottle/messages.pb.h"

namespace unthrottle::learner {

class LearnerBackend {
 public:
  virtual ~LearnerBackend() = default;

  virtual const SacParams& params() const = 0;
  // Gradient steps applied so far (including those of a loaded checkpoint).
  virtual uint64_t updates() const = 0;
  // log_alpha in force now (alpha = exp(log_alpha); entropy off uses alpha = 0 regardless).
  virtual double log_alpha() const = 0;

  // One gradient step, docs/ALGORITHM.md section 1 steps 2-7, in that order, on `batch` (any
  // positive size B). The reparameterisation noise is drawn from the learner's generator
  // (seeded from DeriveSeed(seed, kLearnerNoise)): B x A for s, then B x A for s'.
  // Throws BatchError, with nothing changed (the generator included), when the batch has a
  // missing array or a non-finite value.
  virtual UpdateDiagnostics Update(const BatchView& batch) = 0;
  // The same step with the given noise; the learner's generator is neither used nor advanced.
  virtual UpdateDiagnostics Update(const BatchView& batch, const UpdateNoise& noise) = 0;

  // The actor's weights as the acting policy reads them (messages.proto PolicyWeights).
  virtual msg::PolicyWeights ExportPolicy(uint64_t version) const = 0;

  // Everything the next update depends on: all networks, optimiser states, log_alpha, the
  // update count and the generator. env_steps and config are left to the caller.
  virtual ckpt::Checkpoint SaveCheckpoint() const = 0;
  // Restores what SaveCheckpoint wrote, so that the next update equals the one the saved
  // learner would have made. The entropy mode stays this learner's own (a warm start may
  // switch it: frozen then holds the loaded alpha). The generator is restored only from a
  // checkpoint of the same backend. Throws CheckpointError naming the first thing that does
  // not fit (spaces, hidden sizes, a missing or misshapen tensor); nothing is changed then.
  virtual void LoadCheckpoint(const ckpt::Checkpoint& checkpoint) = 0;
};

// The backend named by sac.backend, initialised from DeriveSeed(run_seed, kLearnerInit).
// Throws std::invalid_argument naming a bad field or an unknown backend, std::runtime_error
// naming where it looked when the LibTorch backend's module cannot be loaded.
std::unique_ptr<LearnerBackend> MakeLearnerBackend(int obs_dim, int act_dim,
                                                   const config::SacConfig& sac, uint64_t run_seed);

}  // namespace unthrottle::learner
