#include "learner/checkpoint_layout.h"

#include <algorithm>
#include <cmath>

#include "learner/checkpoint_file.h"

namespace unthrottle::learner {
namespace {

void CheckTensor(const msg::Tensor& proto, const std::vector<int64_t>& shape,
                 const std::string& what) {
  const std::vector<int64_t> stored(proto.shape().begin(), proto.shape().end());
  if (stored != shape)
    throw CheckpointError("checkpoint " + what + " has shape " + ShapeText(stored) +
                          ", this learner needs " + ShapeText(shape));
  int64_t count = 1;
  for (int64_t extent : shape) count *= extent;
  if (proto.data_size() != count)
    throw CheckpointError("checkpoint " + what + " has " + std::to_string(proto.data_size()) +
                          " values for shape " + ShapeText(shape));
  for (float value : proto.data())
    if (!std::isfinite(value))
      throw CheckpointError("checkpoint " + what + " has a non-finite value");
}

void CheckOptimizer(const ckpt::OptimizerState& stored, const std::vector<NamedShape>& slots,
                    const std::string& which) {
  std::vector<bool> seen(slots.size(), false);
  for (const auto& slot : stored.slots()) {
    const auto at = std::find_if(slots.begin(), slots.end(), [&](const NamedShape& named) {
      return named.name == slot.name();
    });
    if (at == slots.end())
      throw CheckpointError("checkpoint " + which + " optimiser has a slot for unknown parameter " +
                            slot.name());
    const size_t index = static_cast<size_t>(at - slots.begin());
    if (seen[index])
      throw CheckpointError("checkpoint " + which + " optimiser has " + slot.name() + " twice");
    seen[index] = true;
    if (slot.step() < 0)
      throw CheckpointError("checkpoint " + which + " optimiser step of " + slot.name() +
                            " is negative");
    CheckTensor(slot.exp_avg(), at->shape, which + " optimiser exp_avg of " + slot.name());
    CheckTensor(slot.exp_avg_sq(), at->shape, which + " optimiser exp_avg_sq of " + slot.name());
  }
}

}  // namespace

std::string ShapeText(const std::vector<int64_t>& shape) {
  std::string text = "[";
  for (size_t i = 0; i < shape.size(); ++i) text += (i > 0 ? ", " : "") + std::to_string(shape[i]);
  return text + "]";
}

void TensorToProto(const std::string& name, const std::vector<int64_t>& shape, const float* values,
                   int64_t count, msg::Tensor& out) {
  out.set_name(name);
  for (int64_t extent : shape) out.add_shape(extent);
  out.mutable_data()->Resize(static_cast<int>(count), 0.0f);
  std::copy_n(values, count, out.mutable_data()->mutable_data());
}

std::map<std::string, const msg::Tensor*> CheckCheckpoint(const ckpt::Checkpoint& checkpoint,
                                                          const SacParams& params,
                                                          const CheckpointLayout& layout) {
  if (checkpoint.format_version() != kCheckpointFormatVersion)
    throw CheckpointError("checkpoint format version " +
                          std::to_string(checkpoint.format_version()) + " is not " +
                          std::to_string(kCheckpointFormatVersion));
  const std::vector<int64_t> hidden(checkpoint.hidden().begin(), checkpoint.hidden().end());
  const std::vector<int64_t> own_hidden(params.hidden.begin(), params.hidden.end());
  if (static_cast<int>(checkpoint.obs_dim()) != params.obs_dim ||
      static_cast<int>(checkpoint.act_dim()) != params.act_dim || hidden != own_hidden)
    throw CheckpointError("checkpoint is for obs_dim " + std::to_string(checkpoint.obs_dim()) +
                          ", act_dim " + std::to_string(checkpoint.act_dim()) + ", hidden " +
                          ShapeText(hidden) + "; this learner has " +
                          std::to_string(params.obs_dim) + ", " + std::to_string(params.act_dim) +
                          ", " + ShapeText(own_hidden));
  std::map<std::string, const msg::Tensor*> stored;
  for (const auto& tensor : checkpoint.parameters())
    if (!stored.emplace(tensor.name(), &tensor).second)
      throw CheckpointError("checkpoint has parameter " + tensor.name() + " twice");
  for (const NamedShape& parameter : layout.parameters) {
    const auto found = stored.find(parameter.name);
    if (found == stored.end())
      throw CheckpointError("checkpoint lacks parameter " + parameter.name);
    CheckTensor(*found->second, parameter.shape, "parameter " + parameter.name);
  }
  if (stored.size() != layout.parameters.size()) {
    for (const auto& [name, tensor] : stored) {
      const bool known = std::any_of(
          layout.parameters.begin(), layout.parameters.end(),
          [&name = name](const NamedShape& parameter) { return parameter.name == name; });
      if (!known) throw CheckpointError("checkpoint has unknown parameter " + name);
    }
  }
  CheckOptimizer(checkpoint.actor_optimizer(), layout.actor_optimizer, "actor");
  CheckOptimizer(checkpoint.critic_optimizer(), layout.critic_optimizer, "critic");
  CheckOptimizer(checkpoint.alpha_optimizer(), layout.alpha_optimizer, "alpha");
  if (!std::isfinite(checkpoint.log_alpha()))
    throw CheckpointError("checkpoint log_alpha is not finite");
  return stored;
}

}  // namespace unthrottle::learner
