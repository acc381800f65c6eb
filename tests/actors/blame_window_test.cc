#include "actors/blame_window.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <vector>

#include "actors/env.h"
#include "actors/transition.h"
#include "tests/actors/scripted_env.h"

namespace unthrottle::actors {
namespace {

constexpr int kActDim = 2;

// Mean actions recorded at collection: dimension 0 cycles through in-band, below-band,
// above-band (past 1 - delta) and negative in-band values; dimension 1 is always in band.
constexpr float kCycle[] = {0.95f, 0.5f, 0.9995f, -0.93f};
constexpr float kCycleInBand[] = {1, 0, 0, 1};
constexpr float kAlwaysInBand = -0.92f;

std::vector<float> MeanAction(int step) { return {kCycle[step % 4], kAlwaysInBand}; }

const BlameRule kGated{/*history=*/100, /*a_on=*/0.9, /*delta=*/0.001, /*has_failures=*/true};

// Runs one episode of `env` through `window` as an actor does; `after_step(k, out)` sees the
// batch after k steps (before the episode-end flush).
msg::TransitionBatch RunEpisode(
    Env& env, BlameWindow& window, uint64_t episode_id = 0,
    const std::function<void(int, const msg::TransitionBatch&)>& after_step = nullptr) {
  msg::TransitionBatch out;
  Transition transition(env.spec().obs_dim, env.spec().act_dim);
  env.Reset(/*seed=*/1, transition.obs.data());
  for (int step = 0;; ++step) {
    transition.mean_action = MeanAction(step);
    transition.action = transition.mean_action;
    const StepResult result = env.Step(transition.action.data(), transition.next_obs.data());
    transition.reward = result.reward;
    transition.terminated = result.terminated;
    transition.truncated = result.truncated;
    transition.episode_id = episode_id;
    transition.step_in_episode = step;
    window.Add(transition, out);
    if (after_step) after_step(step + 1, out);
    if (result.terminated || result.truncated) {
      window.Flush(result.failure, out);
      return out;
    }
    transition.obs = transition.next_obs;
  }
}

float Blame(const msg::TransitionBatch& batch, int i, int d) {
  return batch.blame(i * kActDim + d);
}

TEST(BlameWindowTest, FailedEpisodeBlamesExactlyTheLastHistoryTransitionsInTheBand) {
  ScriptedEnv env(/*length=*/250, ScriptedEnv::Ending::kCrash, /*has_failures=*/true);
  BlameWindow window(1, kActDim, kGated);
  const msg::TransitionBatch out = RunEpisode(env, window);
  ASSERT_EQ(out.count(), 250u);
  ASSERT_EQ(out.blame_size(), 250 * kActDim);
  for (int i = 0; i < 250; ++i) {
    EXPECT_EQ(out.step_in_episode(i), static_cast<uint32_t>(i)) << "sent in collection order";
    if (i < 150) {
      EXPECT_EQ(Blame(out, i, 0), 0.0f) << i;
      EXPECT_EQ(Blame(out, i, 1), 0.0f) << i;
    } else {
      EXPECT_EQ(Blame(out, i, 0), kCycleInBand[i % 4]) << i;
      EXPECT_EQ(Blame(out, i, 1), 1.0f) << i;
    }
  }
}

TEST(BlameWindowTest, HoldsTheMostRecentHistoryTransitionsUnsent) {
  ScriptedEnv env(/*length=*/250, ScriptedEnv::Ending::kCrash, /*has_failures=*/true);
  BlameWindow window(1, kActDim, kGated);
  RunEpisode(env, window, /*episode_id=*/0, [&](int steps, const msg::TransitionBatch& out) {
    EXPECT_EQ(out.count(), static_cast<uint32_t>(std::max(0, steps - 100))) << steps;
    EXPECT_EQ(window.held(), std::min(steps, 100)) << steps;
  });
  EXPECT_EQ(window.held(), 0);
}

TEST(BlameWindowTest, OutOfRoadIsAFailure) {
  ScriptedEnv env(/*length=*/120, ScriptedEnv::Ending::kOutOfRoad, /*has_failures=*/true);
  BlameWindow window(1, kActDim, kGated);
  const msg::TransitionBatch out = RunEpisode(env, window);
  ASSERT_EQ(out.count(), 120u);
  EXPECT_EQ(Blame(out, 19, 1), 0.0f);
  EXPECT_EQ(Blame(out, 20, 1), 1.0f);
  EXPECT_EQ(Blame(out, 20, 0), kCycleInBand[0]);
}

TEST(BlameWindowTest, SuccessfulEpisodeGivesBlameZero) {
  ScriptedEnv env(/*length=*/150, ScriptedEnv::Ending::kSuccess, /*has_failures=*/true);
  BlameWindow window(1, kActDim, kGated);
  const msg::TransitionBatch out = RunEpisode(env, window);
  ASSERT_EQ(out.count(), 150u);
  for (float blame : out.blame()) EXPECT_EQ(blame, 0.0f);
}

TEST(BlameWindowTest, TimedOutEpisodeGivesBlameZero) {
  ScriptedEnv env(/*length=*/150, ScriptedEnv::Ending::kTimeOut, /*has_failures=*/true);
  BlameWindow window(1, kActDim, kGated);
  const msg::TransitionBatch out = RunEpisode(env, window);
  ASSERT_EQ(out.count(), 150u);
  EXPECT_TRUE(out.truncated(149));
  for (float blame : out.blame()) EXPECT_EQ(blame, 0.0f);
}

TEST(BlameWindowTest, FailedEpisodeShorterThanTheWindowIsBlamedWhole) {
  ScriptedEnv env(/*length=*/30, ScriptedEnv::Ending::kCrash, /*has_failures=*/true);
  BlameWindow window(1, kActDim, kGated);
  const msg::TransitionBatch out =
      RunEpisode(env, window, /*episode_id=*/0, [](int steps, const msg::TransitionBatch& out) {
        EXPECT_EQ(out.count(), 0u) << "nothing leaves before the episode ends";
      });
  ASSERT_EQ(out.count(), 30u);
  for (int i = 0; i < 30; ++i) {
    EXPECT_EQ(Blame(out, i, 0), kCycleInBand[i % 4]) << i;
    EXPECT_EQ(Blame(out, i, 1), 1.0f) << i;
  }
}

TEST(BlameWindowTest, NextEpisodeStartsWithAnEmptyWindow) {
  BlameWindow window(1, kActDim, kGated);
  ScriptedEnv succeeds(/*length=*/50, ScriptedEnv::Ending::kSuccess, /*has_failures=*/true);
  RunEpisode(succeeds, window, /*episode_id=*/0);
  ScriptedEnv crashes(/*length=*/10, ScriptedEnv::Ending::kCrash, /*has_failures=*/true);
  const msg::TransitionBatch out = RunEpisode(crashes, window, /*episode_id=*/1);
  ASSERT_EQ(out.count(), 10u);
  for (uint64_t id : out.episode_id()) EXPECT_EQ(id, 1u);
  EXPECT_EQ(Blame(out, 0, 1), 1.0f);
}

TEST(BlameWindowTest, EnvironmentWithoutFailuresSendsAtOnceWithBlameOne) {
  ScriptedEnv env(/*length=*/40, ScriptedEnv::Ending::kTimeOut, /*has_failures=*/false);
  BlameWindow window(1, kActDim, BlameRule{100, 0.9, 0.001, /*has_failures=*/false});
  const msg::TransitionBatch out =
      RunEpisode(env, window, /*episode_id=*/0, [&](int steps, const msg::TransitionBatch& out) {
        EXPECT_EQ(out.count(), static_cast<uint32_t>(steps));
        EXPECT_EQ(window.held(), 0);
      });
  ASSERT_EQ(out.count(), 40u);
  for (float blame : out.blame()) EXPECT_EQ(blame, 1.0f);
}

TEST(BlameWindowTest, BandIncludesBothEdgesAndBothSigns) {
  const BlameRule rule{/*history=*/10, /*a_on=*/0.5, /*delta=*/0.25, /*has_failures=*/true};
  BlameWindow window(1, /*act_dim=*/1, rule);
  msg::TransitionBatch out;
  const std::vector<float> means = {0.5f, 0.75f, -0.5f, -0.75f, 0.4999f, 0.7501f, 0.0f, 1.0f};
  const std::vector<float> expected = {1, 1, 1, 1, 0, 0, 0, 0};
  Transition transition(1, 1);
  for (float mean : means) {
    transition.mean_action = {mean};
    window.Add(transition, out);
  }
  window.Flush(msg::FAILURE_CRASH, out);
  ASSERT_EQ(out.count(), means.size());
  for (size_t i = 0; i < means.size(); ++i) EXPECT_EQ(out.blame(i), expected[i]) << means[i];
}

TEST(BlameWindowTest, StoppingMidEpisodeReleasesHeldTransitionsWithBlameZero) {
  BlameWindow window(1, kActDim, kGated);
  msg::TransitionBatch out;
  Transition transition(1, kActDim);
  transition.mean_action = {0.95f, 0.95f};
  for (int i = 0; i < 7; ++i) window.Add(transition, out);
  EXPECT_EQ(out.count(), 0u);
  window.Flush(msg::FAILURE_NONE, out);
  EXPECT_EQ(out.count(), 7u);
  EXPECT_EQ(window.held(), 0);
  for (float blame : out.blame()) EXPECT_EQ(blame, 0.0f);
}

TEST(BlameWindowTest, AWindowHoldingWhatAnotherHeldEndsTheEpisodeAsThatOneWould) {
  BlameWindow original(1, kActDim, kGated), copy(1, kActDim, kGated);
  msg::TransitionBatch original_out, copy_out;
  Transition transition(1, kActDim);
  // Past a wrap of the ring, so the oldest held is not at its start.
  for (int step = 0; step < 117; ++step) {
    transition.mean_action = MeanAction(step);
    transition.step_in_episode = step;
    original.Add(transition, original_out);
  }
  copy.Hold(original.Held());
  EXPECT_EQ(copy.held(), 100);
  for (int step = 117; step < 130; ++step) {
    transition.mean_action = MeanAction(step);
    transition.step_in_episode = step;
    msg::TransitionBatch ignored;
    original.Add(transition, ignored);
    copy.Add(transition, copy_out);
  }
  original_out.Clear();
  original.Flush(msg::FAILURE_CRASH, original_out);
  copy.Flush(msg::FAILURE_CRASH, copy_out);
  ASSERT_EQ(copy_out.count(), 113u) << "13 pushed out, then the 100 held";
  // The copy's last 100 are what the original flushed, blame included.
  copy_out.set_obs_dim(1);
  copy_out.set_act_dim(kActDim);
  msg::TransitionBatch copy_flushed;
  for (int i = 13; i < 113; ++i) {
    const Transition row = TransitionAt(copy_out, i);
    AppendTransition(row, copy_out.blame().data() + i * kActDim, copy_flushed);
  }
  EXPECT_EQ(copy_flushed.SerializeAsString(), original_out.SerializeAsString());
  EXPECT_EQ(copy_out.step_in_episode(0), 17u) << "the oldest held by the copy left first";
}

TEST(BlameWindowTest, RefusesToHoldMoreThanItsHistoryOrOtherDimensions) {
  BlameWindow window(1, kActDim, BlameRule{/*history=*/3, 0.9, 0.001, /*has_failures=*/true});
  EXPECT_THROW(window.Hold(std::vector<Transition>(4, Transition(1, kActDim))),
               std::invalid_argument);
  EXPECT_THROW(window.Hold({Transition(1, /*act_dim=*/3)}), std::invalid_argument);
  EXPECT_EQ(window.held(), 0);
  BlameWindow without_failures(1, kActDim, BlameRule{3, 0.9, 0.001, /*has_failures=*/false});
  EXPECT_THROW(without_failures.Hold({Transition(1, kActDim)}), std::invalid_argument);
}

TEST(BlameWindowTest, ZeroHistoryHoldsNothingAndBlamesNothing) {
  ScriptedEnv env(/*length=*/5, ScriptedEnv::Ending::kCrash, /*has_failures=*/true);
  BlameWindow window(1, kActDim, BlameRule{/*history=*/0, 0.9, 0.001, /*has_failures=*/true});
  const msg::TransitionBatch out = RunEpisode(env, window);
  ASSERT_EQ(out.count(), 5u);
  for (float blame : out.blame()) EXPECT_EQ(blame, 0.0f);
}

TEST(BlameWindowTest, RejectsTransitionOfOtherDimensions) {
  BlameWindow window(1, kActDim, kGated);
  msg::TransitionBatch out;
  EXPECT_THROW(window.Add(Transition(1, /*act_dim=*/3), out), std::invalid_argument);
  EXPECT_THROW(window.Add(Transition(/*obs_dim=*/4, kActDim), out), std::invalid_argument);
  EXPECT_EQ(out.count(), 0u);
}

TEST(BlameWindowTest, RejectsNegativeHistory) {
  EXPECT_THROW(BlameWindow(1, kActDim, BlameRule{-1, 0.9, 0.001, true}), std::invalid_argument);
}

}  // namespace
}  // namespace unthrottle::actors
