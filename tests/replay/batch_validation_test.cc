#include "replay/batch_validation.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "tests/replay/test_data.h"

namespace unthrottle::replay {
namespace {

using test_data::kActDim;
using test_data::kObsDim;
using test_data::MakeBatch;
using ::testing::HasSubstr;

BatchSpec Spec() {
  return BatchSpec{/*obs_dim=*/kObsDim, /*act_dim=*/kActDim, /*num_actors=*/4,
                   /*envs_per_actor=*/2};
}

std::string Reason(const msg::TransitionBatch& batch) {
  const std::optional<std::string> reason = ValidateBatch(batch, Spec());
  return reason.value_or("<accepted>");
}

TEST(BatchValidationTest, AcceptsAWellFormedBatch) {
  EXPECT_EQ(ValidateBatch(MakeBatch(/*actor=*/3, /*first_step=*/1, /*count=*/5), Spec()),
            std::nullopt);
}

TEST(BatchValidationTest, AcceptsAnEmptyBatch) {
  EXPECT_EQ(ValidateBatch(MakeBatch(/*actor=*/0, /*first_step=*/1, /*count=*/0), Spec()),
            std::nullopt);
}

TEST(BatchValidationTest, RejectsBatchWithNaNNamingFieldAndRow) {
  msg::TransitionBatch batch = MakeBatch(/*actor=*/0, /*first_step=*/1, /*count=*/4);
  batch.set_obs(2 * kObsDim + 1, std::numeric_limits<float>::quiet_NaN());
  EXPECT_THAT(Reason(batch), HasSubstr("obs row 2 (element 1) is nan"));
}

TEST(BatchValidationTest, RejectsNonFiniteValuesInEveryFloatField) {
  const float inf = std::numeric_limits<float>::infinity();
  const std::vector<std::pair<std::string, std::function<void(msg::TransitionBatch&)>>> cases{
      {"action row 1", [&](msg::TransitionBatch& b) { b.set_action(1 * kActDim, inf); }},
      {"mean_action row 3", [&](msg::TransitionBatch& b) { b.set_mean_action(3 * kActDim, -inf); }},
      {"reward row 0", [&](msg::TransitionBatch& b) { b.set_reward(0, inf); }},
      {"next_obs row 2", [&](msg::TransitionBatch& b) { b.set_next_obs(2 * kObsDim + 2, NAN); }},
  };
  for (const auto& [expected, corrupt] : cases) {
    msg::TransitionBatch batch = MakeBatch(/*actor=*/0, /*first_step=*/1, /*count=*/4);
    corrupt(batch);
    EXPECT_THAT(Reason(batch), HasSubstr(expected));
  }
}

TEST(BatchValidationTest, RejectsWrongObservationDimension) {
  const msg::TransitionBatch batch =
      MakeBatch(/*actor=*/0, /*first_step=*/1, /*count=*/2, /*obs_dim=*/kObsDim + 1);
  EXPECT_THAT(Reason(batch), HasSubstr("obs_dim is 4, the run's observation space has 3"));
}

TEST(BatchValidationTest, RejectsWrongActionDimension) {
  const msg::TransitionBatch batch =
      MakeBatch(/*actor=*/0, /*first_step=*/1, /*count=*/2, /*obs_dim=*/kObsDim, /*act_dim=*/1);
  EXPECT_THAT(Reason(batch), HasSubstr("act_dim is 1, the run's action space has 2"));
}

TEST(BatchValidationTest, RejectsBlameOtherThanZeroOrOne) {
  msg::TransitionBatch batch = MakeBatch(/*actor=*/0, /*first_step=*/1, /*count=*/3);
  batch.set_blame(1 * kActDim + 1, 2.0f);
  EXPECT_THAT(Reason(batch), HasSubstr("blame row 1 (element 1) is 2, must be 0 or 1"));
}

TEST(BatchValidationTest, RejectsActorIdOutsideTheRun) {
  EXPECT_THAT(Reason(MakeBatch(/*actor=*/4, /*first_step=*/1, /*count=*/1)),
              HasSubstr("actor_id 4 is not below num_actors 4"));
}

TEST(BatchValidationTest, RejectsEnvIndexOutsideTheActor) {
  msg::TransitionBatch batch = MakeBatch(/*actor=*/0, /*first_step=*/1, /*count=*/3);
  batch.set_env_index(2, 2);
  EXPECT_THAT(Reason(batch), HasSubstr("env_index row 2 is 2, not below envs_per_actor 2"));
}

TEST(BatchValidationTest, RejectsActorStepsBelowCount) {
  msg::TransitionBatch batch = MakeBatch(/*actor=*/0, /*first_step=*/1, /*count=*/3);
  batch.set_actor_steps(2);
  EXPECT_THAT(Reason(batch), HasSubstr("actor_steps 2 is below count 3"));
}

TEST(BatchValidationTest, RejectsEveryArrayWhoseLengthDisagreesWithCount) {
  using Mutation = std::function<void(msg::TransitionBatch&)>;
  const std::vector<std::pair<std::string, Mutation>> cases{
      {"obs has 8 values, expected count 3 * obs_dim 3 = 9",
       [](msg::TransitionBatch& b) { b.mutable_obs()->RemoveLast(); }},
      {"action has 7 values, expected count 3 * act_dim 2 = 6",
       [](msg::TransitionBatch& b) { b.add_action(0); }},
      {"mean_action has 5 values",
       [](msg::TransitionBatch& b) { b.mutable_mean_action()->RemoveLast(); }},
      {"reward has 2 values, expected count 3 = 3",
       [](msg::TransitionBatch& b) { b.mutable_reward()->RemoveLast(); }},
      {"next_obs has 10 values", [](msg::TransitionBatch& b) { b.add_next_obs(0); }},
      {"terminated has 4 values", [](msg::TransitionBatch& b) { b.add_terminated(false); }},
      {"truncated has 2 values",
       [](msg::TransitionBatch& b) { b.mutable_truncated()->RemoveLast(); }},
      {"blame has 5 values", [](msg::TransitionBatch& b) { b.mutable_blame()->RemoveLast(); }},
      {"env_index has 4 values", [](msg::TransitionBatch& b) { b.add_env_index(0); }},
      {"episode_id has 2 values",
       [](msg::TransitionBatch& b) { b.mutable_episode_id()->RemoveLast(); }},
      {"step_in_episode has 4 values", [](msg::TransitionBatch& b) { b.add_step_in_episode(0); }},
      {"policy_version has 2 values",
       [](msg::TransitionBatch& b) { b.mutable_policy_version()->RemoveLast(); }},
      {"obs has 9 values, expected count 4 * obs_dim 3 = 12",
       [](msg::TransitionBatch& b) { b.set_count(4); }},
  };
  for (const auto& [expected, mutate] : cases) {
    msg::TransitionBatch batch = MakeBatch(/*actor=*/0, /*first_step=*/1, /*count=*/3);
    mutate(batch);
    EXPECT_THAT(Reason(batch), HasSubstr(expected));
  }
}

}  // namespace
}  // namespace unthrottle::replay
