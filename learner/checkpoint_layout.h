#pragma once
// What both backends' checkpoints hold (checkpoint.proto), checked in one place: a backend
// describes its tensors by name and shape, and a checkpoint is compared against that
// description before anything is loaded, so the torch and eigen backends accept and refuse
// exactly the same checkpoints with the same words.

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "learner/sac_params.h"
#include "unthrottle/checkpoint.pb.h"
#include "unthrottle/messages.pb.h"

namespace unthrottle::learner {

// checkpoint.proto's layout version, written by both backends.
constexpr uint32_t kCheckpointFormatVersion = 1;

struct NamedShape {
  std::string name;
  std::vector<int64_t> shape;
};

// A backend's tensors in checkpoint terms. Optimiser slots name the parameter they belong to.
struct CheckpointLayout {
  std::vector<NamedShape> parameters;  // actor., critic1., critic2., target1., target2.
  std::vector<NamedShape> actor_optimizer, critic_optimizer, alpha_optimizer;
};

// "[64, 2]".
std::string ShapeText(const std::vector<int64_t>& shape);

// Writes `count` values of `shape` from `values` as a named tensor.
void TensorToProto(const std::string& name, const std::vector<int64_t>& shape, const float* values,
                   int64_t count, msg::Tensor& out);

// Throws CheckpointError naming the first thing that does not fit: the format version, the
// spaces or hidden sizes of `params`, a parameter missing, repeated, unknown, of another shape
// or not finite, an optimiser slot of an unknown parameter, repeated, with a negative step or
// moments of another shape, or a non-finite log_alpha. Returns the checkpoint's parameter
// tensors by name (pointers into `checkpoint`).
std::map<std::string, const msg::Tensor*> CheckCheckpoint(const ckpt::Checkpoint& checkpoint,
                                                          const SacParams& params,
                                                          const CheckpointLayout& layout);

}  // namespace unthrottle::learner
