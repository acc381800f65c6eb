#pragma once
// The acting policy: the actor network's forward pass in Eigen, evaluated from the weights
// message, so actors never link LibTorch. Matches the learner's network to 1e-5.

#include <Eigen/Dense>

#include <cstdint>
#include <vector>

#include "unthrottle/messages.pb.h"

namespace unthrottle::actors {

class EigenPolicy {
 public:
  // Throws std::invalid_argument naming the tensor whose name or shape does not fit.
  explicit EigenPolicy(const msg::PolicyWeights& weights);

  uint64_t version() const { return version_; }
  int obs_dim() const { return obs_dim_; }
  int act_dim() const { return act_dim_; }

  // obs: n x obs_dim, row-major. Writes mu and log_std (clamped to [-20, 2]), n x act_dim.
  void Forward(const float* obs, int n, float* mu, float* log_std);
  // mean_action = tanh(mu); action = tanh(mu + exp(log_std) * noise) with noise n x act_dim
  // standard normal, or action = mean_action when noise is null (deterministic).
  void Act(const float* obs, int n, const float* noise, float* action, float* mean_action);

 private:
  using Matrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  using Vector = Eigen::VectorXf;
  struct Layer {
    Matrix weight;  // [out, in]
    Vector bias;
  };
  uint64_t version_ = 0;
  int obs_dim_ = 0;
  int act_dim_ = 0;
  std::vector<Layer> hidden_;
  Layer mu_;
  Layer log_std_;
  // Scratch activations, reused across calls.
  std::vector<Matrix> activations_;
  Matrix mu_out_, log_std_out_;
};

}  // namespace unthrottle::actors
