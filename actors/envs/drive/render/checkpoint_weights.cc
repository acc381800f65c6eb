#include "actors/envs/drive/render/checkpoint_weights.h"

#include <fstream>
#include <stdexcept>

namespace unthrottle::drive {

ckpt::Checkpoint ReadLearnerCheckpoint(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot open the learner checkpoint");
  ckpt::Checkpoint checkpoint;
  if (!checkpoint.ParseFromIstream(&in)) {
    throw std::runtime_error(path + ": not a learner checkpoint (ckpt.Checkpoint)");
  }
  return checkpoint;
}

msg::PolicyWeights ActorWeights(const ckpt::Checkpoint& checkpoint) {
  static const std::string kPrefix = "actor.";
  msg::PolicyWeights weights;
  weights.set_version(checkpoint.updates());
  weights.set_obs_dim(checkpoint.obs_dim());
  weights.set_act_dim(checkpoint.act_dim());
  for (const msg::Tensor& tensor : checkpoint.parameters()) {
    if (tensor.name().compare(0, kPrefix.size(), kPrefix) != 0) continue;
    msg::Tensor* copy = weights.add_tensors();
    *copy = tensor;
    copy->set_name(tensor.name().substr(kPrefix.size()));
  }
  if (weights.tensors_size() == 0) {
    throw std::invalid_argument("learner checkpoint has no actor.* parameters");
  }
  return weights;
}

}  // namespace unthrottle::drive
