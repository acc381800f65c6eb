// Viewing a received SampleBatch in place, and the checks that keep bad data out of updates.

#include "learner/batch.h"

#include <gtest/gtest.h>

#include <limits>

#include "learner/sac_params.h"

namespace unthrottle::learner {
namespace {

msg::SampleBatch MakeBatch(int rows, int obs_dim, int act_dim) {
  msg::SampleBatch batch;
  batch.set_request_index(1);
  batch.set_batch_size(rows);
  batch.set_obs_dim(obs_dim);
  batch.set_act_dim(act_dim);
  for (int i = 0; i < rows * obs_dim; ++i) {
    batch.add_obs(0.5f * i);
    batch.add_next_obs(-0.5f * i);
  }
  for (int i = 0; i < rows * act_dim; ++i) {
    batch.add_action(0.1f);
    batch.add_blame(1.0f);
  }
  for (int i = 0; i < rows; ++i) {
    batch.add_reward(1.0f);
    batch.add_terminated(0.0f);
    batch.add_truncated(0.0f);
  }
  return batch;
}

TEST(ViewSampleBatch, PointsIntoTheMessageWithoutCopying) {
  const msg::SampleBatch batch = MakeBatch(4, 3, 2);
  const BatchView view = ViewSampleBatch(batch, 3, 2, /*batch_size=*/4);
  EXPECT_EQ(view.size, 4);
  EXPECT_EQ(view.obs, batch.obs().data());
  EXPECT_EQ(view.next_obs, batch.next_obs().data());
  EXPECT_EQ(view.action, batch.action().data());
  EXPECT_EQ(view.reward, batch.reward().data());
  EXPECT_EQ(view.terminated, batch.terminated().data());
  EXPECT_EQ(view.blame, batch.blame().data());
}

TEST(ViewSampleBatch, RejectsWrongDimensionsAndSizes) {
  EXPECT_THROW(ViewSampleBatch(MakeBatch(4, 3, 2), 3, 1, 4), BatchError);
  EXPECT_THROW(ViewSampleBatch(MakeBatch(4, 3, 2), 3, 2, 8), BatchError);
  msg::SampleBatch short_reward = MakeBatch(4, 3, 2);
  short_reward.mutable_reward()->RemoveLast();
  try {
    ViewSampleBatch(short_reward, 3, 2, 4);
    FAIL();
  } catch (const BatchError& error) {
    EXPECT_STREQ(error.what(), "batch.reward has 3 values, expected 4");
  }
  msg::SampleBatch empty = MakeBatch(0, 3, 2);
  EXPECT_THROW(ViewSampleBatch(empty, 3, 2, 0), BatchError);
}

TEST(CheckBatch, NamesTheFirstNonFiniteValueWithItsRowAndColumn) {
  msg::SampleBatch batch = MakeBatch(4, 3, 2);
  batch.set_next_obs(2 * 3 + 1, std::numeric_limits<float>::infinity());
  try {
    CheckBatch(ViewSampleBatch(batch, 3, 2, 4), 3, 2);
    FAIL();
  } catch (const BatchError& error) {
    EXPECT_STREQ(error.what(), "batch.next_obs[2, 1] is inf");
  }
  batch = MakeBatch(4, 3, 2);
  batch.set_reward(3, std::numeric_limits<float>::quiet_NaN());
  try {
    CheckBatch(ViewSampleBatch(batch, 3, 2, 4), 3, 2);
    FAIL();
  } catch (const BatchError& error) {
    EXPECT_STREQ(error.what(), "batch.reward[3] is nan");
  }
  EXPECT_NO_THROW(CheckBatch(ViewSampleBatch(MakeBatch(4, 3, 2), 3, 2, 4), 3, 2));
}

TEST(CheckBatch, RejectsTerminatedAndBlameFlagsOtherThanZeroOrOne) {
  msg::SampleBatch batch = MakeBatch(4, 3, 2);
  batch.set_terminated(1, 0.5f);
  try {
    CheckBatch(ViewSampleBatch(batch, 3, 2, 4), 3, 2);
    FAIL();
  } catch (const BatchError& error) {
    EXPECT_STREQ(error.what(), "batch.terminated[1] is 0.500000, expected 0 or 1");
  }
  batch = MakeBatch(4, 3, 2);
  batch.set_blame(2 * 2 + 1, -1.0f);
  try {
    CheckBatch(ViewSampleBatch(batch, 3, 2, 4), 3, 2);
    FAIL();
  } catch (const BatchError& error) {
    EXPECT_STREQ(error.what(), "batch.blame[2, 1] is -1.000000, expected 0 or 1");
  }
}

TEST(CheckBatch, RejectsAMissingArray) {
  const msg::SampleBatch batch = MakeBatch(4, 3, 2);
  BatchView view = ViewSampleBatch(batch, 3, 2, 4);
  view.blame = nullptr;
  EXPECT_THROW(CheckBatch(view, 3, 2), BatchError);
}

TEST(ResolveSacParams, FillsTheDefaultsOfTheAlgorithm) {
  const SacParams params = ResolveSacParams(/*obs_dim=*/259, /*act_dim=*/2, config::SacConfig());
  EXPECT_EQ(params.hidden, (std::vector<int>{64, 64}));
  EXPECT_EQ(params.target_entropy, -2.0);
  EXPECT_EQ(params.bypass_dims, (std::vector<bool>{true, true}));
  EXPECT_TRUE(params.bypass_off);
  EXPECT_EQ(params.a_on, 0.9);
  EXPECT_EQ(params.delta, 0.001);
  EXPECT_EQ(params.learning_rate, 3e-4);
  EXPECT_EQ(params.gamma, 0.99);
  EXPECT_EQ(params.tau, 0.005);
  EXPECT_EQ(params.num_threads, 1);
  EXPECT_EQ(params.entropy, config::ENTROPY_AUTO);
}

TEST(ResolveSacParams, RestrictsTheBypassToTheConfiguredDimensions) {
  config::SacConfig sac;
  sac.add_bypass_dims(1);
  sac.set_target_entropy(-0.5);
  const SacParams params = ResolveSacParams(4, 3, sac);
  EXPECT_EQ(params.bypass_dims, (std::vector<bool>{false, true, false}));
  EXPECT_EQ(params.target_entropy, -0.5);
}

TEST(ResolveSacParams, RejectsInconsistentFieldsByName) {
  config::SacConfig sac;
  sac.add_bypass_dims(3);
  try {
    ResolveSacParams(4, 3, sac);
    FAIL();
  } catch (const std::invalid_argument& error) {
    EXPECT_EQ(std::string(error.what()).rfind("sac.bypass_dims:", 0), 0u) << error.what();
  }
  EXPECT_THROW(ResolveSacParams(0, 3, config::SacConfig()), std::invalid_argument);
  config::SacConfig band;
  band.set_a_on(0.95);
  band.set_delta(0.1);
  EXPECT_THROW(ResolveSacParams(4, 3, band), std::invalid_argument);
}

}  // namespace
}  // namespace unthrottle::learner
