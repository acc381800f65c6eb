#pragma once
// MetaDrive's PPO expert (metadrive/examples/ppo_expert/numpy_expert.py): a 275-256-256-4 tanh
// MLP on the lidar-state observation with num_others = 4, whose first two outputs are the
// deterministic action. Loaded from expert_weights.npz.

#include <string>
#include <vector>

namespace unthrottle::drive {

class ExpertPolicy {
 public:
  static constexpr int kObsDim = 275;

  // Throws std::runtime_error on an unreadable file or a member with the wrong shape.
  explicit ExpertPolicy(const std::string& npz_path);

  // The mean action [steering, throttle_brake] for a 275-dimensional observation, with
  // numpy_expert's obs_correction (obs[10] and obs[15] flipped) applied to a copy.
  void Act(const float* obs, float action[2]) const;

 private:
  std::vector<float> w1_, b1_, w2_, b2_, w3_, b3_;  // kernels row-major (in, out)
  int hidden1_ = 0, hidden2_ = 0, outputs_ = 0;
};

}  // namespace unthrottle::drive
