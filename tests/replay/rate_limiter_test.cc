#include "replay/rate_limiter.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <vector>

#include "common/run_protocol.h"
#include "common/seeding.h"

namespace unthrottle::replay {
namespace {

RateLimiterOptions Options(uint64_t learning_starts, double updates_per_step,
                           uint64_t max_step_lead, uint64_t total_steps, uint32_t num_actors) {
  RateLimiterOptions options;
  options.learning_starts = learning_starts;
  options.updates_per_step = updates_per_step;
  options.max_step_lead = max_step_lead;
  options.total_steps = total_steps;
  options.num_actors = num_actors;
  return options;
}

// The learner's number of updates for the run (U of common/run_protocol.h).
uint64_t TotalUpdates(const RateLimiterOptions& options) {
  config::RunConfig config;
  config.set_total_steps(static_cast<int64_t>(options.total_steps));
  config.mutable_replay()->set_learning_starts(static_cast<int64_t>(options.learning_starts));
  config.mutable_replay()->set_updates_per_step(options.updates_per_step);
  return RunProtocol(config).total_updates();
}

uint64_t SumOfCredit(const RateLimiter& limiter) {
  uint64_t sum = 0;
  for (uint32_t i = 0; i < limiter.options().num_actors; ++i) sum += limiter.actor_credit(i);
  return sum;
}

TEST(RateLimiterTest, BlocksSamplesUntilLearningStartsReached) {
  RateLimiter limiter(Options(/*learning_starts=*/100, /*updates_per_step=*/1.0,
                              /*max_step_lead=*/1, /*total_steps=*/1000, /*num_actors=*/1));
  limiter.RecordInsert(/*actor_id=*/0, /*steps=*/100);
  EXPECT_FALSE(limiter.CanServe(1));
  limiter.RecordInsert(/*actor_id=*/0, /*steps=*/1);
  EXPECT_TRUE(limiter.CanServe(1));
  EXPECT_FALSE(limiter.CanServe(2));
}

TEST(RateLimiterTest, RequestKNeedsCeilingOfKOverRatioStepsPastLearningStarts) {
  RateLimiter quarter(Options(/*learning_starts=*/10, /*updates_per_step=*/0.25,
                              /*max_step_lead=*/1, /*total_steps=*/1000, /*num_actors=*/1));
  EXPECT_EQ(quarter.StepsToServe(0), 10u);
  EXPECT_EQ(quarter.StepsToServe(1), 14u);
  EXPECT_EQ(quarter.StepsToServe(2), 18u);
  RateLimiter four(Options(/*learning_starts=*/10, /*updates_per_step=*/4.0,
                           /*max_step_lead=*/1, /*total_steps=*/1000, /*num_actors=*/1));
  for (uint64_t k = 1; k <= 4; ++k) EXPECT_EQ(four.StepsToServe(k), 11u) << "k " << k;
  EXPECT_EQ(four.StepsToServe(5), 12u);
  RateLimiter one_and_half(Options(/*learning_starts=*/0, /*updates_per_step=*/1.5,
                                   /*max_step_lead=*/1, /*total_steps=*/1000, /*num_actors=*/1));
  EXPECT_EQ(one_and_half.StepsToServe(1), 1u);
  EXPECT_EQ(one_and_half.StepsToServe(2), 2u);
  EXPECT_EQ(one_and_half.StepsToServe(3), 2u);
  EXPECT_EQ(one_and_half.StepsToServe(4), 3u);
}

TEST(RateLimiterTest, CeilingIsExactWhereFloatingDivisionRoundsUp) {
  // 21 / 0.7 == 30.000000000000004 in doubles, and 30 * 0.7 == 21: a naive ceil would ask for
  // 31 steps, and a run with total_steps 30 (U = floor(30 * 0.7) = 21) would never finish.
  RateLimiter limiter(Options(/*learning_starts=*/0, /*updates_per_step=*/0.7,
                              /*max_step_lead=*/1, /*total_steps=*/30, /*num_actors=*/1));
  EXPECT_EQ(limiter.StepsToServe(21), 30u);
  limiter.RecordInsert(/*actor_id=*/0, /*steps=*/30);
  EXPECT_TRUE(limiter.CanServe(21));
  RateLimiter thirty_fifth(Options(/*learning_starts=*/0, /*updates_per_step=*/0.35,
                                   /*max_step_lead=*/1, /*total_steps=*/1000, /*num_actors=*/1));
  EXPECT_EQ(thirty_fifth.StepsToServe(21), 60u);
}

TEST(RateLimiterTest, LastUpdateIsServableExactlyAtTotalSteps) {
  for (double ups : {0.1, 0.3, 0.7, 1.0, 1.5, 3.0, 1.0 / 3.0, 2.0 / 3.0}) {
    for (uint64_t ls : {0u, 7u, 100u}) {
      for (uint64_t total : {30u, 101u, 999u, 1000u, 12345u}) {
        const RateLimiterOptions options = Options(ls, ups, /*max_step_lead=*/1, total, 1);
        RateLimiter limiter(options);
        const uint64_t updates = TotalUpdates(options);
        if (updates == 0) continue;
        EXPECT_LE(limiter.StepsToServe(updates), total) << "ups " << ups << " ls " << ls;
        EXPECT_GT(limiter.StepsToServe(updates + 1), total) << "ups " << ups << " ls " << ls;
      }
    }
  }
}

TEST(RateLimiterTest, InitialAllowanceIsLearningStartsPlusFirstRequestPlusLead) {
  EXPECT_EQ(RateLimiter(Options(/*learning_starts=*/100, /*updates_per_step=*/1.0,
                                /*max_step_lead=*/1, /*total_steps=*/1000, /*num_actors=*/1))
                .Allowance(),
            101u);
  EXPECT_EQ(RateLimiter(Options(/*learning_starts=*/100, /*updates_per_step=*/1.0,
                                /*max_step_lead=*/10, /*total_steps=*/1000, /*num_actors=*/1))
                .Allowance(),
            110u);
  EXPECT_EQ(RateLimiter(Options(/*learning_starts=*/100, /*updates_per_step=*/0.5,
                                /*max_step_lead=*/1, /*total_steps=*/1000, /*num_actors=*/1))
                .Allowance(),
            102u);
  EXPECT_EQ(RateLimiter(Options(/*learning_starts=*/100, /*updates_per_step=*/1.0,
                                /*max_step_lead=*/1, /*total_steps=*/50, /*num_actors=*/1))
                .Allowance(),
            50u);
}

TEST(RateLimiterTest, LockstepServesEveryRequestAtExactlyLearningStartsPlusK) {
  const RateLimiterOptions options = Options(/*learning_starts=*/5, /*updates_per_step=*/1.0,
                                             /*max_step_lead=*/1, /*total_steps=*/40,
                                             /*num_actors=*/1);
  RateLimiter limiter(options);
  const uint64_t updates = TotalUpdates(options);
  ASSERT_EQ(updates, 35u);
  uint64_t actor_steps = 0;
  uint64_t next_request = 1;
  while (next_request <= updates || actor_steps < options.total_steps) {
    // With one actor its credit is the global allowance, exactly.
    ASSERT_EQ(limiter.actor_credit(0), limiter.Allowance());
    bool progressed = false;
    if (actor_steps < limiter.actor_credit(0)) {
      ++actor_steps;
      limiter.RecordInsert(/*actor_id=*/0, /*steps=*/1);
      progressed = true;
    }
    if (next_request <= updates && limiter.CanServe(next_request)) {
      EXPECT_EQ(limiter.inserted_total(), options.learning_starts + next_request);
      EXPECT_LE(limiter.Lead(), 1.0);
      limiter.RecordServe();
      ++next_request;
      progressed = true;
    }
    ASSERT_TRUE(progressed) << "deadlock at step " << actor_steps;
  }
  EXPECT_EQ(limiter.inserted_total(), 40u);
  EXPECT_EQ(limiter.served(), 35u);
  EXPECT_DOUBLE_EQ(limiter.MeasuredRatio(), 1.0);
  EXPECT_TRUE(limiter.budget_exhausted());
}

TEST(RateLimiterTest, LockstepActorWaitsAfterEveryStepOnceLearningStarted) {
  RateLimiter limiter(Options(/*learning_starts=*/2, /*updates_per_step=*/1.0,
                              /*max_step_lead=*/1, /*total_steps=*/10, /*num_actors=*/1));
  EXPECT_EQ(limiter.actor_credit(0), 3u);
  limiter.RecordInsert(/*actor_id=*/0, /*steps=*/3);
  EXPECT_EQ(limiter.actor_waits(), 1u);
  limiter.RecordServe();
  EXPECT_EQ(limiter.actor_credit(0), 4u);
  limiter.RecordInsert(/*actor_id=*/0, /*steps=*/1);
  EXPECT_EQ(limiter.actor_waits(), 2u);
}

TEST(RateLimiterTest, CountsLearnerWaitsForRequestsThatArriveEarly) {
  RateLimiter limiter(Options(/*learning_starts=*/3, /*updates_per_step=*/1.0,
                              /*max_step_lead=*/2, /*total_steps=*/10, /*num_actors=*/1));
  limiter.RecordRequest(1);
  limiter.RecordRequest(2);
  EXPECT_EQ(limiter.learner_waits(), 2u);
  limiter.RecordInsert(/*actor_id=*/0, /*steps=*/4);
  limiter.RecordRequest(3);
  EXPECT_EQ(limiter.learner_waits(), 3u);
  limiter.RecordServe();
  limiter.RecordInsert(/*actor_id=*/0, /*steps=*/1);
  limiter.RecordRequest(2);
  EXPECT_EQ(limiter.learner_waits(), 3u);
}

TEST(RateLimiterTest, FreeRunningRatioConvergesToUpdatesPerStep) {
  const RateLimiterOptions options = Options(/*learning_starts=*/100, /*updates_per_step=*/0.5,
                                             /*max_step_lead=*/1000, /*total_steps=*/10100,
                                             /*num_actors=*/2);
  RateLimiter limiter(options);
  const uint64_t updates = TotalUpdates(options);
  uint64_t next_request = 1;
  std::vector<uint64_t> steps(2, 0);
  while (limiter.inserted_total() < options.total_steps || next_request <= updates) {
    bool progressed = false;
    // Actors run as far as their credit lets them, ten steps at a time.
    for (uint32_t actor = 0; actor < 2; ++actor) {
      const uint64_t room = limiter.actor_credit(actor) - steps[actor];
      const uint64_t taken = std::min<uint64_t>(room, 10);
      if (taken == 0) continue;
      steps[actor] += taken;
      limiter.RecordInsert(actor, taken);
      progressed = true;
    }
    EXPECT_LE(limiter.Lead(), 1000.0 + 2.0);
    if (next_request <= updates && limiter.CanServe(next_request)) {
      limiter.RecordServe();
      ++next_request;
      progressed = true;
    }
    ASSERT_TRUE(progressed);
  }
  EXPECT_EQ(limiter.served(), 5000u);
  EXPECT_NEAR(limiter.MeasuredRatio(), 0.5, 1e-12);
  EXPECT_NEAR(limiter.Lead(), 0.0, 1e-9);
}

TEST(RateLimiterTest, SumOfCreditNeverExceedsAllowanceOrTotalSteps) {
  const RateLimiterOptions options = Options(/*learning_starts=*/10, /*updates_per_step=*/2.0,
                                             /*max_step_lead=*/7, /*total_steps=*/300,
                                             /*num_actors=*/3);
  RateLimiter limiter(options);
  const uint64_t updates = TotalUpdates(options);
  Rng rng(/*seed=*/5);
  std::vector<uint64_t> steps(3, 0);
  std::vector<uint64_t> last_credit(3, 0);
  uint64_t next_request = 1;
  int idle_rounds = 0;
  while (limiter.inserted_total() < options.total_steps || next_request <= updates) {
    ASSERT_LT(idle_rounds, 1000) << "no progress";
    const uint64_t choice = rng.UniformIndex(4);
    if (choice < 3) {
      const uint32_t actor = static_cast<uint32_t>(choice);
      if (steps[actor] < limiter.actor_credit(actor)) {
        ++steps[actor];
        limiter.RecordInsert(actor, 1);
        idle_rounds = 0;
      } else {
        ++idle_rounds;
      }
    } else if (next_request <= updates && limiter.CanServe(next_request)) {
      limiter.RecordServe();
      ++next_request;
      idle_rounds = 0;
    } else {
      ++idle_rounds;
    }
    ASSERT_LE(SumOfCredit(limiter), limiter.Allowance());
    ASSERT_LE(limiter.Allowance(), options.total_steps);
    ASSERT_EQ(SumOfCredit(limiter), limiter.granted_total());
    for (uint32_t actor = 0; actor < 3; ++actor) {
      ASSERT_GE(limiter.actor_credit(actor), last_credit[actor]) << "credit went down";
      last_credit[actor] = limiter.actor_credit(actor);
    }
  }
  EXPECT_EQ(SumOfCredit(limiter), options.total_steps);
  EXPECT_EQ(limiter.served(), updates);
  EXPECT_TRUE(limiter.budget_exhausted());
}

TEST(RateLimiterTest, SplitsTheInitialAllowanceEvenlyWithRemainderToLowestIds) {
  RateLimiter limiter(Options(/*learning_starts=*/10, /*updates_per_step=*/1.0,
                              /*max_step_lead=*/3, /*total_steps=*/1000, /*num_actors=*/4));
  EXPECT_EQ(limiter.Allowance(), 13u);
  EXPECT_EQ(limiter.actor_credit(0), 4u);
  EXPECT_EQ(limiter.actor_credit(1), 3u);
  EXPECT_EQ(limiter.actor_credit(2), 3u);
  EXPECT_EQ(limiter.actor_credit(3), 3u);
}

TEST(RateLimiterTest, NewCreditGoesToTheActorThatUsedItsCredit) {
  RateLimiter limiter(Options(/*learning_starts=*/0, /*updates_per_step=*/1.0,
                              /*max_step_lead=*/4, /*total_steps=*/1000, /*num_actors=*/2));
  ASSERT_EQ(limiter.actor_credit(0), 2u);
  ASSERT_EQ(limiter.actor_credit(1), 2u);
  limiter.RecordInsert(/*actor_id=*/0, /*steps=*/2);
  limiter.RecordServe();
  EXPECT_EQ(limiter.actor_credit(0), 3u);
  EXPECT_EQ(limiter.actor_credit(1), 2u);
  limiter.RecordServe();
  EXPECT_EQ(limiter.actor_credit(0), 4u);
  EXPECT_EQ(limiter.actor_credit(1), 2u);
}

TEST(RateLimiterTest, TwoLockstepActorsTakeTurns) {
  RateLimiter limiter(Options(/*learning_starts=*/0, /*updates_per_step=*/1.0,
                              /*max_step_lead=*/1, /*total_steps=*/1000, /*num_actors=*/2));
  std::vector<uint64_t> steps(2, 0);
  std::vector<uint32_t> order;
  for (int round = 0; round < 6; ++round) {
    for (uint32_t actor = 0; actor < 2; ++actor) {
      if (steps[actor] < limiter.actor_credit(actor)) {
        ++steps[actor];
        limiter.RecordInsert(actor, 1);
        order.push_back(actor);
      }
    }
    limiter.RecordServe();
  }
  EXPECT_EQ(order, (std::vector<uint32_t>{0, 1, 0, 1, 0, 1}));
}

TEST(RateLimiterTest, BudgetIsExhaustedOnceTotalStepsAreGranted) {
  RateLimiter limiter(Options(/*learning_starts=*/3, /*updates_per_step=*/1.0,
                              /*max_step_lead=*/1, /*total_steps=*/5, /*num_actors=*/1));
  EXPECT_EQ(limiter.Allowance(), 4u);
  EXPECT_FALSE(limiter.budget_exhausted());
  limiter.RecordInsert(/*actor_id=*/0, /*steps=*/4);
  limiter.RecordServe();
  EXPECT_EQ(limiter.actor_credit(0), 5u);
  EXPECT_TRUE(limiter.budget_exhausted());
}

TEST(RateLimiterTest, LearningStartsBeyondTotalStepsGrantsEverythingAndServesNothing) {
  RateLimiter limiter(Options(/*learning_starts=*/100, /*updates_per_step=*/1.0,
                              /*max_step_lead=*/1, /*total_steps=*/50, /*num_actors=*/2));
  EXPECT_EQ(limiter.actor_credit(0) + limiter.actor_credit(1), 50u);
  EXPECT_TRUE(limiter.budget_exhausted());
  limiter.RecordInsert(/*actor_id=*/0, /*steps=*/25);
  limiter.RecordInsert(/*actor_id=*/1, /*steps=*/25);
  EXPECT_FALSE(limiter.CanServe(1));
  EXPECT_EQ(limiter.actor_waits(), 0u);
}

TEST(RateLimiterTest, RaisesCreditOfAnActorThatRanPastIt) {
  RateLimiter limiter(Options(/*learning_starts=*/0, /*updates_per_step=*/1.0,
                              /*max_step_lead=*/1, /*total_steps=*/100, /*num_actors=*/2));
  limiter.RecordInsert(/*actor_id=*/1, /*steps=*/5);
  EXPECT_EQ(limiter.actor_credit(1), 5u);
  EXPECT_EQ(limiter.granted_total(), 6u);
}

TEST(RateLimiterTest, RestoreContinuesFromTheSavedState) {
  const RateLimiterOptions options = Options(/*learning_starts=*/2, /*updates_per_step=*/1.0,
                                             /*max_step_lead=*/2, /*total_steps=*/50,
                                             /*num_actors=*/2);
  RateLimiter original(options);
  original.RecordInsert(/*actor_id=*/0, /*steps=*/2);
  original.RecordInsert(/*actor_id=*/1, /*steps=*/1);
  original.RecordRequest(1);
  original.RecordServe();
  RateLimiter restored(options);
  restored.Restore(original.state());
  EXPECT_EQ(restored.inserted_total(), 3u);
  EXPECT_EQ(restored.served(), 1u);
  EXPECT_EQ(restored.granted_total(), original.granted_total());
  for (uint32_t actor = 0; actor < 2; ++actor) {
    EXPECT_EQ(restored.actor_credit(actor), original.actor_credit(actor));
    EXPECT_EQ(restored.actor_inserted(actor), original.actor_inserted(actor));
  }
  EXPECT_EQ(restored.learner_waits(), original.learner_waits());
  original.RecordServe();
  restored.RecordServe();
  EXPECT_EQ(restored.actor_credit(0), original.actor_credit(0));
  EXPECT_EQ(restored.actor_credit(1), original.actor_credit(1));
}

TEST(RateLimiterTest, RestoreRefusesStateThatDoesNotFit) {
  const RateLimiterOptions options = Options(/*learning_starts=*/0, /*updates_per_step=*/1.0,
                                             /*max_step_lead=*/1, /*total_steps=*/50,
                                             /*num_actors=*/2);
  RateLimiter limiter(options);
  RateLimiter::State state = limiter.state();
  state.actor_credit.pop_back();
  EXPECT_THROW(limiter.Restore(state), std::invalid_argument);
  state = limiter.state();
  state.inserted_total = 1;
  EXPECT_THROW(limiter.Restore(state), std::invalid_argument);
  state = limiter.state();
  state.actor_inserted[0] = state.actor_credit[0] + 1;
  state.inserted_total = state.actor_inserted[0];
  EXPECT_THROW(limiter.Restore(state), std::invalid_argument);
}

// Blame windows: an actor reports more steps collected than it sent transitions; the
// collected steps pace requests and credit.
TEST(RateLimiterTest, ServesAndGrantsOnCollectedStepsWhileTransitionsAreHeldBack) {
  RateLimiter limiter(Options(/*learning_starts=*/10, /*updates_per_step=*/1.0,
                              /*max_step_lead=*/1, /*total_steps=*/100, /*num_actors=*/1));
  EXPECT_EQ(limiter.actor_credit(0), 11u);
  limiter.RecordInsert(0, /*steps=*/1);            // one transition left the window ...
  limiter.RecordCollected(0, /*actor_steps=*/11);  // ... after 11 steps
  EXPECT_EQ(limiter.inserted_total(), 1u);
  EXPECT_EQ(limiter.collected_total(), 11u);
  EXPECT_EQ(limiter.actor_collected(0), 11u);
  EXPECT_TRUE(limiter.CanServe(1));
  EXPECT_FALSE(limiter.CanServe(2));
  EXPECT_EQ(limiter.actor_waits(), 1u);
  limiter.RecordServe();
  EXPECT_EQ(limiter.actor_credit(0), 12u);
  // A report of fewer steps (a batch sent again) changes nothing.
  limiter.RecordCollected(0, /*actor_steps=*/5);
  EXPECT_EQ(limiter.collected_total(), 11u);
  // A step reported without a transition is enough for the next request.
  limiter.RecordCollected(0, /*actor_steps=*/12);
  EXPECT_TRUE(limiter.CanServe(2));
  EXPECT_DOUBLE_EQ(limiter.MeasuredRatio(), 0.5);
}

TEST(RateLimiterTest, RestoreTakesCollectedStepsOrTheInsertedOnesAndRefusesFewer) {
  const RateLimiterOptions options = Options(/*learning_starts=*/0, /*updates_per_step=*/1.0,
                                             /*max_step_lead=*/8, /*total_steps=*/100,
                                             /*num_actors=*/1);
  RateLimiter::State state;
  state.inserted_total = 3;
  state.actor_inserted = {3};
  state.actor_credit = {8};
  RateLimiter old_snapshot(options);
  old_snapshot.Restore(state);  // no collected steps: a snapshot from before they counted
  EXPECT_EQ(old_snapshot.collected_total(), 3u);
  state.actor_collected = {6};
  RateLimiter restored(options);
  restored.Restore(state);
  EXPECT_EQ(restored.collected_total(), 6u);
  EXPECT_TRUE(restored.CanServe(6));
  state.actor_collected = {2};
  EXPECT_THROW(restored.Restore(state), std::invalid_argument);
  state.actor_collected = {9};
  EXPECT_THROW(restored.Restore(state), std::invalid_argument);  // past its credit
}

TEST(RateLimiterTest, RefusesUnusableOptions) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(RateLimiter(Options(0, /*updates_per_step=*/0.0, 1, 10, 1)), std::invalid_argument);
  EXPECT_THROW(RateLimiter(Options(0, /*updates_per_step=*/nan, 1, 10, 1)), std::invalid_argument);
  EXPECT_THROW(RateLimiter(Options(0, 1.0, /*max_step_lead=*/0, 10, 1)), std::invalid_argument);
  EXPECT_THROW(RateLimiter(Options(0, 1.0, 1, /*total_steps=*/0, 1)), std::invalid_argument);
  EXPECT_THROW(RateLimiter(Options(0, 1.0, 1, 10, /*num_actors=*/0)), std::invalid_argument);
}

// Serves every request the collected steps allow; returns how many.
uint64_t ServeAll(RateLimiter& limiter) {
  uint64_t served = 0;
  while (limiter.CanServe(limiter.served() + 1)) {
    limiter.RecordServe();
    ++served;
  }
  return served;
}

TEST(RateLimiterTest, AWithdrawnActorsUnusedCreditGoesToTheOthersAndTheBudgetCompletes) {
  RateLimiter limiter(Options(/*learning_starts=*/10, /*updates_per_step=*/1.0,
                              /*max_step_lead=*/20, /*total_steps=*/100, /*num_actors=*/2));
  limiter.RecordInsert(0, 5);
  limiter.RecordInsert(1, 5);
  const uint64_t unused_1 = limiter.actor_credit(1) - 5;
  ASSERT_GT(unused_1, 0u);
  const uint64_t credit_0 = limiter.actor_credit(0);
  EXPECT_EQ(limiter.Withdraw(1), unused_1);
  EXPECT_TRUE(limiter.withdrawn(1));
  EXPECT_EQ(limiter.actor_credit(1), 5u);
  EXPECT_EQ(limiter.actor_credit(0), credit_0 + unused_1);
  EXPECT_EQ(limiter.Withdraw(1), 0u);  // once only
  // Actor 0 alone takes the whole rest of the budget, and every update is served.
  for (int round = 0; round < 1000 && !limiter.budget_exhausted(); ++round) {
    const uint64_t more = limiter.actor_credit(0) - limiter.actor_inserted(0);
    limiter.RecordInsert(0, more);
    ServeAll(limiter);
    EXPECT_EQ(limiter.actor_credit(1), 5u);
  }
  const uint64_t more = limiter.actor_credit(0) - limiter.actor_inserted(0);
  limiter.RecordInsert(0, more);
  ServeAll(limiter);
  EXPECT_EQ(limiter.inserted_total(), 100u);
  EXPECT_EQ(limiter.actor_inserted(0), 95u);
  EXPECT_EQ(limiter.served(), 90u);
}

TEST(RateLimiterTest, ARejoinedActorGetsCreditFromTheNextRoomOn) {
  RateLimiter limiter(Options(/*learning_starts=*/0, /*updates_per_step=*/1.0,
                              /*max_step_lead=*/4, /*total_steps=*/1000, /*num_actors=*/2));
  limiter.Withdraw(1);
  EXPECT_EQ(limiter.actor_credit(1), 0u);
  limiter.Rejoin(1);
  EXPECT_FALSE(limiter.withdrawn(1));
  limiter.RecordInsert(0, limiter.actor_credit(0));
  ServeAll(limiter);
  EXPECT_GT(limiter.actor_credit(1), 0u);
  EXPECT_LE(limiter.granted_total(), limiter.Allowance());
}

TEST(RateLimiterTest, WithEveryActorWithdrawnTheRoomWaitsForOneToComeBack) {
  RateLimiter limiter(Options(/*learning_starts=*/0, /*updates_per_step=*/1.0,
                              /*max_step_lead=*/4, /*total_steps=*/1000, /*num_actors=*/1));
  limiter.Withdraw(0);
  EXPECT_EQ(limiter.actor_credit(0), 0u);
  EXPECT_EQ(limiter.granted_total(), 0u);
  limiter.Rejoin(0);
  EXPECT_EQ(limiter.actor_credit(0), limiter.Allowance());  // C_0 == G for one actor again
}

}  // namespace
}  // namespace unthrottle::replay
