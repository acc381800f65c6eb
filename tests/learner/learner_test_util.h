#pragma once
// Batches, noise and state comparisons shared by the learner tests. Values come from the
// project's Rng, so every test sees the same data on every platform.

#include <google/protobuf/util/message_differencer.h>
#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <vector>

#include "common/seeding.h"
#include "learner/backend.h"
#include "unthrottle/checkpoint.pb.h"
#include "unthrottle/config.pb.h"
#include "unthrottle/messages.pb.h"

namespace unthrottle::learner::testing {

struct OwnedBatch {
  int size = 0;
  std::vector<float> obs, action, reward, next_obs, terminated, blame;

  BatchView view() const {
    return BatchView{size,          obs.data(),      action.data(),
                     reward.data(), next_obs.data(), terminated.data(),
                     blame.data()};
  }
};

// Observations ~ N(0, obs_scale^2), actions uniform in [-1, 1], rewards ~ N(0, 1), one row
// in ten terminated, blame 1 with probability `blame_probability`.
inline OwnedBatch RandomBatch(Rng& rng, int size, int obs_dim, int act_dim, double obs_scale = 1.0,
                              double blame_probability = 1.0) {
  OwnedBatch batch;
  batch.size = size;
  for (int i = 0; i < size * obs_dim; ++i) batch.obs.push_back(obs_scale * rng.Normal());
  for (int i = 0; i < size * act_dim; ++i) batch.action.push_back(rng.Uniform(-1, 1));
  for (int i = 0; i < size; ++i) batch.reward.push_back(rng.Normal());
  for (int i = 0; i < size * obs_dim; ++i) batch.next_obs.push_back(obs_scale * rng.Normal());
  for (int i = 0; i < size; ++i) batch.terminated.push_back(rng.Uniform() < 0.1 ? 1.0f : 0.0f);
  for (int i = 0; i < size * act_dim; ++i)
    batch.blame.push_back(rng.Uniform() < blame_probability ? 1.0f : 0.0f);
  return batch;
}

// `rows` as the replay serves them for request `index` (obs_dim and act_dim as drawn), none
// truncated.
inline msg::SampleBatch ToSampleBatch(const OwnedBatch& rows, int obs_dim, int act_dim,
                                      uint64_t index, uint64_t env_steps) {
  msg::SampleBatch batch;
  batch.set_request_index(index);
  batch.set_batch_size(rows.size);
  batch.set_obs_dim(obs_dim);
  batch.set_act_dim(act_dim);
  batch.set_env_steps(env_steps);
  batch.mutable_obs()->Add(rows.obs.begin(), rows.obs.end());
  batch.mutable_action()->Add(rows.action.begin(), rows.action.end());
  batch.mutable_reward()->Add(rows.reward.begin(), rows.reward.end());
  batch.mutable_next_obs()->Add(rows.next_obs.begin(), rows.next_obs.end());
  batch.mutable_terminated()->Add(rows.terminated.begin(), rows.terminated.end());
  batch.mutable_truncated()->Resize(rows.size, 0.0f);
  batch.mutable_blame()->Add(rows.blame.begin(), rows.blame.end());
  return batch;
}

struct OwnedNoise {
  std::vector<float> obs, next_obs;
  UpdateNoise view() const { return UpdateNoise{obs.data(), next_obs.data()}; }
};

inline OwnedNoise RandomNoise(Rng& rng, int size, int act_dim) {
  OwnedNoise noise;
  for (int i = 0; i < size * act_dim; ++i) noise.obs.push_back(rng.Normal());
  for (int i = 0; i < size * act_dim; ++i) noise.next_obs.push_back(rng.Normal());
  return noise;
}

// A SacConfig with the given hidden sizes and arm; everything else at its default.
inline config::SacConfig Sac(std::vector<int> hidden, bool bypass_off = true) {
  config::SacConfig sac;
  for (int size : hidden) sac.add_hidden(size);
  sac.set_bypass_off(bypass_off);
  return sac;
}

// A run a test trains on in milliseconds: T = 100, ls = 10 (U = 90 updates), one hidden
// layer of 8, one thread.
inline config::RunConfig SmallTrainingRun(int obs_dim, int act_dim, int batch_size) {
  config::RunConfig config;
  config.set_total_steps(100);
  config.mutable_env()->set_obs_dim(obs_dim);
  config.mutable_env()->set_act_dim(act_dim);
  config.mutable_replay()->set_learning_starts(10);
  config.mutable_sac()->add_hidden(8);
  config.mutable_sac()->set_batch_size(batch_size);
  config.mutable_sac()->set_num_threads(1);
  return config;
}

inline bool SameCheckpoint(const ckpt::Checkpoint& a, const ckpt::Checkpoint& b,
                           std::string* difference = nullptr) {
  google::protobuf::util::MessageDifferencer differencer;
  if (difference) differencer.ReportDifferencesToString(difference);
  return differencer.Compare(a, b);
}

inline const msg::Tensor& FindTensor(const ckpt::Checkpoint& checkpoint, const std::string& name) {
  for (const auto& tensor : checkpoint.parameters())
    if (tensor.name() == name) return tensor;
  ADD_FAILURE() << "no parameter " << name;
  static const msg::Tensor kEmpty;
  return kEmpty;
}

// The parameters whose names start with `prefix`, compared value by value.
inline bool SameParameters(const ckpt::Checkpoint& a, const ckpt::Checkpoint& b,
                           const std::string& prefix) {
  for (const auto& tensor : a.parameters()) {
    if (tensor.name().rfind(prefix, 0) != 0) continue;
    const msg::Tensor& other = FindTensor(b, tensor.name());
    if (tensor.data_size() != other.data_size()) return false;
    for (int i = 0; i < tensor.data_size(); ++i)
      if (tensor.data(i) != other.data(i)) return false;
  }
  return true;
}

}  // namespace unthrottle::learner::testing
