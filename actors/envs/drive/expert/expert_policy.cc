#include "actors/envs/drive/expert/expert_policy.h"

#include <Eigen/Core>
#include <cmath>
#include <stdexcept>

#include "actors/envs/drive/expert/npz_reader.h"

namespace unthrottle::drive {
namespace {

const NpyArray& Member(const std::map<std::string, NpyArray>& arrays, const std::string& path,
                       const std::string& name, std::vector<int64_t> shape) {
  const auto found = arrays.find("default_policy/" + name);
  if (found == arrays.end()) throw std::runtime_error(path + ": no member default_policy/" + name);
  if (found->second.shape != shape) {
    std::string want, got;
    for (auto d : shape) want += std::to_string(d) + " ";
    for (auto d : found->second.shape) got += std::to_string(d) + " ";
    throw std::runtime_error(path + ": default_policy/" + name + " has shape [" + got +
                             "], want [" + want + "]");
  }
  return found->second;
}

}  // namespace

ExpertPolicy::ExpertPolicy(const std::string& npz_path) {
  const auto arrays = ReadNpz(npz_path);
  const auto k1 = arrays.find("default_policy/fc_1/kernel");
  if (k1 == arrays.end() || k1->second.shape.size() != 2) {
    throw std::runtime_error(npz_path + ": no 2-D member default_policy/fc_1/kernel");
  }
  hidden1_ = static_cast<int>(k1->second.shape[1]);
  if (k1->second.shape[0] != kObsDim) {
    throw std::runtime_error(npz_path + ": fc_1/kernel takes " +
                             std::to_string(k1->second.shape[0]) + " inputs, want 275");
  }
  w1_ = k1->second.data;
  b1_ = Member(arrays, npz_path, "fc_1/bias", {hidden1_}).data;
  const auto k2 = arrays.find("default_policy/fc_2/kernel");
  if (k2 == arrays.end() || k2->second.shape.size() != 2) {
    throw std::runtime_error(npz_path + ": no 2-D member default_policy/fc_2/kernel");
  }
  hidden2_ = static_cast<int>(k2->second.shape[1]);
  w2_ = Member(arrays, npz_path, "fc_2/kernel", {hidden1_, hidden2_}).data;
  b2_ = Member(arrays, npz_path, "fc_2/bias", {hidden2_}).data;
  const auto k3 = arrays.find("default_policy/fc_out/kernel");
  if (k3 == arrays.end() || k3->second.shape.size() != 2 || k3->second.shape[1] < 2) {
    throw std::runtime_error(npz_path +
                             ": no member default_policy/fc_out/kernel with >= 2 outputs");
  }
  outputs_ = static_cast<int>(k3->second.shape[1]);
  w3_ = Member(arrays, npz_path, "fc_out/kernel", {hidden2_, outputs_}).data;
  b3_ = Member(arrays, npz_path, "fc_out/bias", {outputs_}).data;
}

void ExpertPolicy::Act(const float* obs, float action[2]) const {
  using RowMatrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  using Row = Eigen::Matrix<float, 1, Eigen::Dynamic>;
  Row x = Eigen::Map<const Row>(obs, kObsDim);
  x[10] = 1.0f - x[10];
  x[15] = 1.0f - x[15];
  const Eigen::Map<const RowMatrix> w1(w1_.data(), kObsDim, hidden1_);
  const Eigen::Map<const RowMatrix> w2(w2_.data(), hidden1_, hidden2_);
  const Eigen::Map<const RowMatrix> w3(w3_.data(), hidden2_, outputs_);
  const Row h1 = (x * w1 + Eigen::Map<const Row>(b1_.data(), hidden1_)).array().tanh().matrix();
  const Row h2 = (h1 * w2 + Eigen::Map<const Row>(b2_.data(), hidden2_)).array().tanh().matrix();
  const Row out = h2 * w3 + Eigen::Map<const Row>(b3_.data(), outputs_);
  action[0] = out[0];
  action[1] = out[1];
}

}  // namespace unthrottle::drive
