// The learner's step on each index's batch, shared by the learner role and serial mode: a
// fitting batch trains, a bad one is rejected without a gradient step, too many rejections in
// a row end the role; weights are exported once per version.

#include "learner/train_step.h"

#include <gtest/gtest.h>

#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>

#include "learner/run_backend.h"
#include "tests/learner/learner_test_util.h"

namespace unthrottle::learner {
namespace {

constexpr int kObs = 2;
constexpr int kAct = 1;
constexpr int kBatch = 8;

config::RunConfig MakeConfig() { return testing::SmallTrainingRun(kObs, kAct, kBatch); }

msg::SampleBatch Batch(Rng& rng, uint64_t index, bool nan_reward) {
  msg::SampleBatch batch = testing::ToSampleBatch(testing::RandomBatch(rng, kBatch, kObs, kAct),
                                                  kObs, kAct, index, /*env_steps=*/10 + index);
  if (nan_reward) batch.set_reward(2, std::numeric_limits<float>::quiet_NaN());
  return batch;
}

// Index done + 1 with `batch`, requested and taken from the core as a host does before the
// step.
msg::SampleBatch Take(LearnerCore& core, msg::SampleBatch batch) {
  core.OpenWindow({});
  EXPECT_TRUE(core.Receive(std::move(batch), {}));
  std::optional<msg::SampleBatch> next = core.TakeNext();
  EXPECT_TRUE(next);
  return next.value_or(msg::SampleBatch());
}

TEST(TrainerTest, TrainsOnAFittingBatchAndRejectsABadOneWithoutAGradientStep) {
  const config::RunConfig config = MakeConfig();
  Trainer trainer(MakeRunBackend(config), kBatch);
  LearnerCore core(config, /*repeat_requests=*/false);
  core.Start({});
  Rng rng(5);
  const msg::PolicyWeights before = trainer.Weights(0);
  trainer.TrainOrReject(Take(core, Batch(rng, 1, /*nan_reward=*/true)), core);
  EXPECT_EQ(core.rejected(), 1u);
  EXPECT_EQ(core.trained(), 0u);
  EXPECT_EQ(trainer.backend().ExportPolicy(0).SerializeAsString(), before.SerializeAsString())
      << "a rejected batch changed the weights";
  core.FinishIndex(11, {});

  trainer.TrainOrReject(Take(core, Batch(rng, 2, /*nan_reward=*/false)), core);
  EXPECT_EQ(core.trained(), 1u);
  EXPECT_EQ(core.consecutive_rejections(), 0u);
  EXPECT_NE(trainer.backend().ExportPolicy(0).SerializeAsString(), before.SerializeAsString())
      << "a fitting batch did not train";
}

TEST(TrainerTest, MoreRejectionsInARowThanTheLimitEndTheRoleNamingTheLast) {
  const config::RunConfig config = MakeConfig();
  Trainer trainer(MakeRunBackend(config), kBatch);
  LearnerCore core(config, /*repeat_requests=*/false);
  core.Start({});
  Rng rng(6);
  for (uint64_t k = 1; k <= Trainer::kMaxConsecutiveRejections; ++k) {
    trainer.TrainOrReject(Take(core, Batch(rng, k, /*nan_reward=*/true)), core);
    core.FinishIndex(10 + k, {});
  }
  const uint64_t last = Trainer::kMaxConsecutiveRejections + 1;
  const msg::SampleBatch batch = Take(core, Batch(rng, last, /*nan_reward=*/true));
  try {
    trainer.TrainOrReject(batch, core);
    ADD_FAILURE() << "the 17th rejection in a row did not end the role";
  } catch (const std::runtime_error& error) {
    EXPECT_EQ(std::string(error.what())
                  .rfind("learner: 17 rejected batches in a row, the last "
                         "for index 17: ",
                         0),
              0u)
        << error.what();
  }
}

TEST(TrainerTest, ExportsTheWeightsOncePerVersionAndSnapshotsThem) {
  const config::RunConfig config = MakeConfig();
  Trainer trainer(MakeRunBackend(config), kBatch);
  const msg::PolicyWeights* first = &trainer.Weights(0);
  EXPECT_EQ(&trainer.Weights(0), first);
  EXPECT_EQ(trainer.Weights(0).version(), 0u);
  EXPECT_EQ(trainer.Weights(3).version(), 3u);
  const msg::EvalSnapshot snapshot = trainer.Snapshot(/*env_step=*/40, /*final=*/true,
                                                      /*update=*/3);
  EXPECT_EQ(snapshot.env_step(), 40u);
  EXPECT_TRUE(snapshot.final());
  EXPECT_EQ(snapshot.update(), 3u);
  EXPECT_EQ(snapshot.weights().SerializeAsString(), trainer.Weights(3).SerializeAsString());
}

}  // namespace
}  // namespace unthrottle::learner
