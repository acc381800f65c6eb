// The actor without the wire (actors/actor.h): what it sends for each credit, weights, control
// message and new replay reader; the reconcile with a saved state or with what the replay
// holds, the catch-up of a restarted replay, starting over, the resends while it waits,
// suspend and finish; and its state in the run folder (actors/actor_state_store.h).

#include "actors/actor.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "actor_core_test_util.h"
#include "actors/actor_state_store.h"
#include "actors/env.h"
#include "proto/unthrottle/stats_keys.h"
#include "tests/actors/policy_test_util.h"

namespace unthrottle::actors {
namespace {

using Clock = Actor::Clock;
using std::chrono::milliseconds;
using std::chrono::seconds;
using testing::Credit;

constexpr int kObs = 2;  // the double integrator
constexpr int kAct = 1;

// Two double integrators (they save their running episodes) whose episodes outlast every test, a
// batch of 4 transitions (2 steps), learning_starts 10 and a weight lag that never makes the actor
// wait for weights.
config::RunConfig Config() {
  config::RunConfig config;
  config.set_run_id("actor-test");
  config.set_seed(3);
  config.set_total_steps(60);
  config.mutable_env()->set_name("double_integrator");
  config.mutable_env()->set_max_episode_steps(200);
  config.mutable_replay()->set_learning_starts(10);
  config.mutable_actor()->set_envs_per_actor(2);
  config.mutable_actor()->set_max_weight_lag(100);
  config.mutable_actor()->set_flush_transitions(4);
  config.mutable_actor()->set_flush_ms(1e6);
  return config;
}

// A policy whose samples show its noise (std e^-1).
msg::PolicyWeights Weights(uint64_t version = 0) {
  return HeadBiasWeights(kObs, kAct, /*mu_bias=*/0.1f, /*log_std_bias=*/-1.0f, version);
}

// Appends `more` to `all`, keeping the order of each list.
void Append(Actor::Out& all, Actor::Out more) {
  for (auto& batch : more.resent) all.resent.push_back(std::move(batch));
  for (auto& batch : more.transitions) all.transitions.push_back(std::move(batch));
  for (auto& summary : more.episodes) all.episodes.push_back(std::move(summary));
}

// Steps while the actor decides to step, as the service's loop does.
Actor::Out StepWhileAllowed(Actor& actor, Clock::time_point now) {
  Actor::Out out;
  while (actor.Decide(/*host_stop=*/false, /*save_on_stop=*/false) == ActorCore::Next::kStep)
    Append(out, actor.Step(now));
  return out;
}

std::vector<uint64_t> SentBefore(const std::vector<msg::TransitionBatch>& batches) {
  std::vector<uint64_t> sent_before;
  for (const msg::TransitionBatch& batch : batches) sent_before.push_back(batch.sent_before());
  return sent_before;
}

class ActorTest : public ::testing::Test {
 protected:
  // The actor with a policy, 20 steps taken within a first credit of replay instance 1: five
  // batches of 4 transitions, none acknowledged.
  void StepTwenty(Actor& actor) {
    actor.OnWeights(Weights(), "learner");
    ASSERT_TRUE(actor.OnCredit(Credit(20, 0, 0, 0, /*instance=*/1), start_).transitions.empty());
    const Actor::Out out = StepWhileAllowed(actor, start_);
    ASSERT_EQ(SentBefore(out.transitions), (std::vector<uint64_t>{0, 4, 8, 12, 16}));
    ASSERT_EQ(actor.steps(), 20u);
  }

  const config::RunConfig config_ = Config();
  const Clock::time_point start_{};
};

TEST_F(ActorTest, StepsWithinItsCreditInBatchesThatContinueTheStream) {
  Actor actor(config_, /*actor_id=*/0, start_);
  actor.OnWeights(Weights(), "learner");
  EXPECT_EQ(actor.Decide(false, false), ActorCore::Next::kWaitForCredit);
  actor.OnCredit(Credit(9, 0, 0, 0), start_);
  const Actor::Out out = StepWhileAllowed(actor, start_);
  EXPECT_EQ(actor.steps(), 9u) << "the last step uses one environment: the credit left";
  ASSERT_EQ(out.transitions.size(), 2u) << "a batch per 4 transitions";
  EXPECT_EQ(out.transitions[1].sent_before(), 4u);
  EXPECT_EQ(out.transitions[1].actor_steps(), 8u);
  EXPECT_TRUE(out.resent.empty());
  // The step beyond the last batch goes out when the wait for credit begins, and only then.
  const Actor::Out wait = actor.BeginWait(WaitTally::Wait::kCredit, start_);
  ASSERT_EQ(wait.transitions.size(), 1u);
  EXPECT_EQ(wait.transitions[0].count(), 1u);
  EXPECT_EQ(wait.transitions[0].actor_steps(), 9u);
  EXPECT_TRUE(actor.BeginWait(WaitTally::Wait::kCredit, start_).transitions.empty());
}

// The role sends a batch whose oldest step waited actor.flush_ms; serial mode's actor
// (FlushClock::kOff) waits for the count, an episode's end or a wait.
TEST_F(ActorTest, TheFlushClockSendsAStaleBatchOnlyWhenItIsOn) {
  config::RunConfig stale = config_;
  stale.mutable_actor()->set_flush_ms(10);
  stale.mutable_actor()->set_flush_transitions(8);
  for (const Actor::FlushClock clock : {Actor::FlushClock::kOn, Actor::FlushClock::kOff}) {
    const bool on = clock == Actor::FlushClock::kOn;
    Actor actor(stale, /*actor_id=*/0, start_, clock);
    actor.OnWeights(Weights(), "learner");
    actor.OnCredit(Credit(9, 0, 0, 0), start_);
    EXPECT_TRUE(actor.Step(start_).transitions.empty()) << "2 transitions, 0 s old";
    const Actor::Out later = actor.Step(start_ + seconds(1));
    ASSERT_EQ(later.transitions.size(), on ? 1u : 0u) << "4 transitions, 1 s old; on: " << on;
    if (on) EXPECT_EQ(later.transitions[0].count(), 4u);
  }
}

TEST_F(ActorTest, AnEpisodesEndSendsTheBatchThenItsSummary) {
  config::RunConfig short_episodes = config_;
  short_episodes.mutable_env()->set_max_episode_steps(3);
  Actor actor(short_episodes, 0, start_);
  actor.OnWeights(Weights(), "learner");
  actor.OnCredit(Credit(6, 0, 0, 0), start_);
  const Actor::Out out = StepWhileAllowed(actor, start_);
  ASSERT_EQ(out.episodes.size(), 2u);
  EXPECT_EQ(actor.episodes_ended(), 2u);
  ASSERT_EQ(out.transitions.size(), 2u) << "4 transitions, then the 2 that ended the episodes";
  EXPECT_EQ(out.transitions[1].actor_steps(), 6u);
}

TEST_F(ActorTest, ARestartedActorWithoutStateContinuesTheCountFromWhatTheReplayHolds) {
  Actor actor(config_, 0, start_);
  actor.OnWeights(Weights(), "learner");
  EXPECT_TRUE(actor.OnCredit(Credit(30, 12, 12, 12), start_).transitions.empty());
  EXPECT_EQ(actor.steps(), 12u);
  EXPECT_EQ(actor.core().started_over(), 1u);
  const Actor::Out out = StepWhileAllowed(actor, start_);
  ASSERT_FALSE(out.transitions.empty());
  EXPECT_EQ(out.transitions[0].sent_before(), 12u);
  EXPECT_EQ(out.transitions[0].actor_steps(), 16u);
}

TEST_F(ActorTest, ResumesFromItsSavedStateSendsAgainWhatTheReplayLacksAndContinuesExactly) {
  Actor original(config_, 0, start_);
  StepTwenty(original);
  msg::Control cut;
  cut.set_command(msg::Control::COMMAND_CUT);
  cut.set_update(5);
  original.OnControl(cut);
  ASSERT_EQ(original.Decide(false, false), ActorCore::Next::kSuspend);
  EXPECT_TRUE(original.Suspend(start_).transitions.empty()) << "every step was sent";
  const std::optional<state::ActorState> saved = original.SavedState();
  ASSERT_TRUE(saved);
  EXPECT_EQ(saved->cut_update(), 5u);
  EXPECT_EQ(saved->sent(), 20u);

  Actor resumed(config_, 0, start_);
  resumed.Restore(*saved, "test");
  ASSERT_TRUE(resumed.has_policy()) << "the saved policy is loaded at once";
  // The replay's snapshot holds the first 8 transitions.
  const Actor::Out out = resumed.OnCredit(Credit(20, 8, 8, 8), start_);
  EXPECT_EQ(SentBefore(out.resent), (std::vector<uint64_t>{8, 12, 16}));
  EXPECT_EQ(resumed.steps(), 20u);
  EXPECT_EQ(resumed.core().resent(), 12u);
  EXPECT_EQ(resumed.core().started_over(), 0u);

  // It goes on as an actor that was never cut would have: the same transitions, bit for bit.
  Actor uncut(config_, 0, start_);
  StepTwenty(uncut);
  const msg::Credit more = Credit(30, 20, 20, 20);
  resumed.OnCredit(more, start_ + seconds(1));
  uncut.OnCredit(more, start_ + seconds(1));
  const Actor::Out expected = StepWhileAllowed(uncut, start_ + seconds(1));
  const Actor::Out next = StepWhileAllowed(resumed, start_ + seconds(1));
  ASSERT_EQ(expected.transitions.size(), 2u);
  ASSERT_EQ(next.transitions.size(), 2u);
  for (size_t i = 0; i < 2; ++i)
    EXPECT_EQ(next.transitions[i].SerializeAsString(), expected.transitions[i].SerializeAsString());
}

TEST_F(ActorTest, ASavedStateTheReplayDoesNotFitIsDroppedForWhatTheReplayHolds) {
  Actor original(config_, 0, start_);
  StepTwenty(original);
  original.Suspend(start_);
  Actor resumed(config_, 0, start_);
  resumed.Restore(*original.SavedState(), "test");
  // The replay holds more than the state sent: a newer start of this actor sent them.
  EXPECT_TRUE(resumed.OnCredit(Credit(40, 24, 24, 24), start_).resent.empty());
  EXPECT_EQ(resumed.steps(), 24u);
  EXPECT_EQ(resumed.core().started_over(), 1u);
}

TEST_F(ActorTest, AStateOfAnotherActorIsIgnored) {
  Actor original(config_, 0, start_);
  StepTwenty(original);
  original.Suspend(start_);
  config::RunConfig two = config_;
  two.mutable_actor()->set_num_actors(2);
  Actor other(two, /*actor_id=*/1, start_);
  other.Restore(*original.SavedState(), "test");
  EXPECT_FALSE(other.has_policy());
  msg::Credit first = Credit(20, 8, 0, 0);
  first.set_actor_id(1);
  other.OnWeights(Weights(), "learner");
  EXPECT_TRUE(other.OnCredit(first, start_).resent.empty());
  EXPECT_EQ(other.steps(), 0u);
}

TEST_F(ActorTest, ARestartedReplayGetsWhatItLacksThenTheReportOfTheSteps) {
  Actor actor(config_, 0, start_);
  StepTwenty(actor);
  const Actor::Out out = actor.OnCredit(Credit(20, 8, 8, 8, /*instance=*/2), start_ + seconds(1));
  EXPECT_EQ(SentBefore(out.resent), (std::vector<uint64_t>{8, 12, 16}));
  ASSERT_EQ(out.transitions.size(), 1u);
  EXPECT_EQ(out.transitions[0].count(), 0u);
  EXPECT_EQ(out.transitions[0].actor_steps(), 20u);
  EXPECT_EQ(out.transitions[0].sent_before(), 20u);
  EXPECT_EQ(actor.core().resent(), 12u);
  EXPECT_EQ(actor.steps(), 20u) << "nothing collected anew";
}

TEST_F(ActorTest, ARestartedReplayBeyondTheResendLogIsContinuedFromWithFreshEpisodes) {
  Actor actor(config_, 0, start_);
  StepTwenty(actor);
  // The replay's snapshot covered all 20, so the log dropped them; then it restarted from an
  // older snapshot holding 8.
  msg::Credit persisted = Credit(20, 20, 20, 20, /*instance=*/1);
  persisted.set_actor_persisted(20);
  actor.OnCredit(persisted, start_);
  const Actor::Out out = actor.OnCredit(Credit(20, 8, 8, 8, /*instance=*/2), start_);
  EXPECT_TRUE(out.resent.empty());
  EXPECT_TRUE(out.transitions.empty());
  EXPECT_EQ(actor.steps(), 8u);
  EXPECT_EQ(actor.core().sent(), 8u);
  EXPECT_EQ(actor.core().started_over(), 1u);
  const Actor::Out next = StepWhileAllowed(actor, start_);
  ASSERT_FALSE(next.transitions.empty());
  EXPECT_EQ(next.transitions[0].sent_before(), 8u);
  EXPECT_EQ(next.transitions[0].step_in_episode(0), 0u) << "a fresh episode";
}

TEST_F(ActorTest, ACreditTakenBackBelowTheStepsTakenStartsOverFromWhatTheReplayHolds) {
  Actor actor(config_, 0, start_);
  StepTwenty(actor);
  // Declared lost with 16 of its transitions in the replay: its credit is cut back to them.
  EXPECT_TRUE(actor.OnCredit(Credit(16, 40, 16, 16), start_).resent.empty());
  EXPECT_EQ(actor.steps(), 16u);
  EXPECT_EQ(actor.core().sent(), 16u);
  EXPECT_EQ(actor.core().started_over(), 1u);
  EXPECT_EQ(actor.Decide(false, false), ActorCore::Next::kWaitForCredit);
}

TEST_F(ActorTest, WhileWaitingWhatTheReplayLacksGoesOutAgainAfterTheResendTime) {
  Actor actor(config_, 0, start_);
  StepTwenty(actor);
  // The replay took the first two batches; the others were lost.
  actor.OnCredit(Credit(20, 8, 8, 8), start_ + seconds(1));
  EXPECT_TRUE(actor.ResendIfStuck(start_ + seconds(5)).transitions.empty());
  const Actor::Out out = actor.ResendIfStuck(start_ + seconds(6));
  EXPECT_EQ(SentBefore(out.resent), (std::vector<uint64_t>{8, 12, 16}));
  ASSERT_EQ(out.transitions.size(), 1u);
  EXPECT_EQ(out.transitions[0].actor_steps(), 20u);
  EXPECT_EQ(actor.resends(), 1u);
  EXPECT_EQ(actor.core().resent(), 12u);
  const msg::Stats stats = actor.TakeStats(start_ + seconds(6), {}, {});
  EXPECT_EQ(stats.values().at("resends"), 1.0);
  EXPECT_EQ(stats.values().at("resent"), 12.0);
}

TEST_F(ActorTest, ANewReaderAfterAReplayRestartGetsWhatItLacksAtOnce) {
  Actor actor(config_, 0, start_);
  EXPECT_TRUE(actor.OnReplayReaders(/*readers=*/1, start_).transitions.empty());
  StepTwenty(actor);
  // The restarted replay's first credit came before its reader matched: the catch-up went to
  // the dead replay's reader only, still matched.
  ASSERT_FALSE(actor.OnCredit(Credit(20, 8, 8, 8, /*instance=*/2), start_).resent.empty());
  const Actor::Out out = actor.OnReplayReaders(2, start_ + milliseconds(100));
  EXPECT_EQ(SentBefore(out.resent), (std::vector<uint64_t>{8, 12, 16}))
      << "at once, not after the resend time";
  ASSERT_EQ(out.transitions.size(), 1u);
  EXPECT_EQ(out.transitions[0].actor_steps(), 20u);
  EXPECT_EQ(actor.resends(), 1u);
  EXPECT_TRUE(actor.OnReplayReaders(3, start_ + milliseconds(200)).resent.empty())
      << "sent to the new reader once";
  EXPECT_TRUE(actor.ResendIfStuck(start_ + seconds(5)).transitions.empty())
      << "the resend time counts from the resend to the new reader";
}

TEST_F(ActorTest, ANewReaderSendsNothingAgainWithoutARestartTheReplayHasNotConfirmed) {
  Actor actor(config_, 0, start_);
  actor.OnReplayReaders(1, start_);
  StepTwenty(actor);
  actor.OnCredit(Credit(20, 8, 8, 8), start_);
  EXPECT_TRUE(actor.OnReplayReaders(2, start_).transitions.empty())
      << "no restart: a lost batch waits for the resend time";
  actor.OnCredit(Credit(20, 8, 8, 8, /*instance=*/2), start_);
  // The catch-up reached the restarted replay: it holds everything before another reader came.
  actor.OnCredit(Credit(20, 20, 20, 20, /*instance=*/2), start_);
  actor.OnReplayReaders(1, start_);
  EXPECT_TRUE(actor.OnReplayReaders(2, start_).transitions.empty());
  EXPECT_EQ(actor.resends(), 0u);
}

TEST_F(ActorTest, SuspendBeforeTheFirstCreditSendsAndSavesNothing) {
  Actor actor(config_, 0, start_);
  actor.OnWeights(Weights(), "learner");
  const Actor::Out out = actor.Suspend(start_);
  EXPECT_TRUE(out.transitions.empty());
  EXPECT_FALSE(actor.SavedState()) << "a state saved before still stands";
}

TEST_F(ActorTest, SuspendSendsThePendingStepsAndSavesTheCountsAndUnacknowledgedBatches) {
  Actor actor(config_, 0, start_);
  actor.OnWeights(Weights(/*version=*/3), "learner");
  actor.OnCredit(Credit(6, 0, 0, 0), start_);
  ASSERT_EQ(StepWhileAllowed(actor, start_).transitions.size(), 1u);
  const Actor::Out out = actor.Suspend(start_);
  ASSERT_EQ(out.transitions.size(), 1u);
  EXPECT_EQ(out.transitions[0].count(), 2u);
  EXPECT_EQ(out.transitions[0].actor_steps(), 6u);
  const std::optional<state::ActorState> saved = actor.SavedState();
  ASSERT_TRUE(saved);
  EXPECT_EQ(saved->sent(), 6u);
  EXPECT_EQ(saved->steps(), 6u);
  EXPECT_EQ(saved->unacknowledged_size(), 2);
  EXPECT_EQ(saved->policy().version(), 3u);
}

// On drive the blame windows hold a running episode's newest transitions: a suspend keeps them
// for the saved state; when that state cannot be written, ReleaseHeld sends them with blame 0,
// so the replay still gets every step.
TEST_F(ActorTest, WhenTheStateIsNotSavedTheHeldTransitionsGoOutWithBlameZero) {
  config::RunConfig config = config_;
  config.mutable_env()->set_name("drive");
  config.mutable_env()->set_max_episode_steps(1000);
  config.mutable_actor()->set_envs_per_actor(1);
  config.mutable_replay()->set_learning_starts(100);  // >= blame_history x envs
  const EnvSpec spec = MakeEnv(config.env())->spec();
  Actor actor(config, 0, start_);
  actor.OnWeights(HeadBiasWeights(spec.obs_dim, spec.act_dim, 0.1f, -1.0f, 0), "learner");
  actor.OnCredit(Credit(30, 0, 0, 0), start_);
  StepWhileAllowed(actor, start_);
  ASSERT_EQ(actor.steps(), 30u);
  const Actor::Out suspended = actor.Suspend(start_);
  uint64_t sent = 0;
  for (const auto& batch : suspended.transitions) sent += batch.count();
  ASSERT_LT(sent, 30u) << "the windows keep the running episode's transitions at a cut";

  const Actor::Out released = actor.ReleaseHeld();
  uint64_t released_count = 0;
  for (const auto& batch : released.transitions) {
    released_count += batch.count();
    for (float blame : batch.blame()) EXPECT_EQ(blame, 0.0f);
  }
  EXPECT_EQ(sent + released_count, 30u);
  EXPECT_EQ(actor.core().sent(), 30u);
}

TEST_F(ActorTest, AFinishedActorSendsEverythingAndStepsOnWhenCreditComesBack) {
  Actor actor(config_, 0, start_);
  actor.OnWeights(Weights(), "learner");
  msg::Credit used = Credit(6, 60, 0, 0);
  used.set_budget_exhausted(true);
  actor.OnCredit(used, start_);
  StepWhileAllowed(actor, start_);
  ASSERT_EQ(actor.Decide(false, false), ActorCore::Next::kFinish);
  const Actor::Out out = actor.Finish(start_);
  ASSERT_EQ(out.transitions.size(), 1u);
  EXPECT_EQ(out.transitions[0].actor_steps(), 6u);
  EXPECT_TRUE(actor.finished());
  EXPECT_EQ(actor.TakeStats(start_, {}, {}).values().at(stats::kFinished), 1.0);
  // A lost actor's credit handed over.
  msg::Credit more = Credit(8, 60, 6, 6);
  more.set_budget_exhausted(true);
  actor.OnCredit(more, start_);
  ASSERT_EQ(actor.Decide(false, false), ActorCore::Next::kStep);
  actor.Step(start_);
  EXPECT_FALSE(actor.finished());
  EXPECT_EQ(actor.steps(), 8u);
}

TEST_F(ActorTest, WeightsOfOtherSpacesAreRejectedAndTheActorKeepsItsPolicy) {
  Actor actor(config_, 0, start_);
  actor.OnWeights(Weights(/*version=*/2), "learner");
  actor.OnWeights(HeadBiasWeights(/*obs_dim=*/5, kAct, 0, 0, /*version=*/3), "stranger");
  EXPECT_EQ(actor.policy_version(), 2u);
  EXPECT_EQ(actor.weights_rejected(), 1u);
}

TEST_F(ActorTest, TheReplayIsTakenForLostAfterTheStatedSilenceOfItsCredit) {
  Actor actor(config_, 0, start_);
  EXPECT_FALSE(actor.ReplayLost(start_ + seconds(100), seconds(60))) << "never heard: discovery";
  actor.OnCredit(Credit(20, 0, 0, 0), start_);
  EXPECT_FALSE(actor.ReplayLost(start_ + seconds(59), seconds(60)));
  const std::optional<std::string> lost = actor.ReplayLost(start_ + seconds(60), seconds(60));
  ASSERT_TRUE(lost);
  EXPECT_NE(lost->find("no credit from the replay for 60 s"), std::string::npos) << *lost;
}

// The actor's state in the run folder (actor_state_store.h).
class ActorStateStoreTest : public ActorTest {
 protected:
  ActorStateStoreTest()
      : run_dir_(std::filesystem::temp_directory_path() /
                 ("actor_state_store_test_" + std::to_string(::getpid()))) {
    std::filesystem::remove_all(run_dir_);
    std::filesystem::create_directories(run_dir_);
  }
  ~ActorStateStoreTest() override { std::filesystem::remove_all(run_dir_); }

  const std::filesystem::path run_dir_;
};

TEST_F(ActorStateStoreTest, WhatASuspendedActorSavesARestartedOneIsHandedBack) {
  Actor original(config_, /*actor_id=*/0, start_);
  original.OnWeights(Weights(/*version=*/4), "learner");
  original.OnCredit(Credit(6, 0, 0, 0), start_);
  StepWhileAllowed(original, start_);
  original.Suspend(start_);
  ASSERT_TRUE(SaveToRunFolder(run_dir_, original));
  EXPECT_TRUE(std::filesystem::exists(run_dir_ / "actor_state" / "actor-0.state"));

  Actor restarted(config_, /*actor_id=*/0, start_);
  ASSERT_TRUE(RestoreFromRunFolder(run_dir_, restarted));
  ASSERT_TRUE(restarted.has_policy()) << "the saved policy is loaded at once";
  EXPECT_EQ(restarted.policy_version(), 4u);
}

TEST_F(ActorStateStoreTest, WithoutASavedStateTheActorStartsAsItIs) {
  Actor actor(config_, 0, start_);
  EXPECT_FALSE(RestoreFromRunFolder(run_dir_, actor));
  EXPECT_FALSE(actor.has_policy());
}

TEST_F(ActorStateStoreTest, AStateThatDoesNotParseIsIgnored) {
  Actor actor(config_, 0, start_);
  const std::filesystem::path path = run_dir_ / "actor_state" / "actor-0.state";
  std::filesystem::create_directories(path.parent_path());
  std::ofstream(path) << "not a state";
  EXPECT_FALSE(RestoreFromRunFolder(run_dir_, actor));
  EXPECT_FALSE(actor.has_policy());
}

TEST_F(ActorStateStoreTest, NothingIsSavedBeforeTheFirstCreditOrWhereTheFolderCannotBeWritten) {
  Actor actor(config_, 0, start_);
  actor.OnWeights(Weights(), "learner");
  EXPECT_FALSE(SaveToRunFolder(run_dir_, actor)) << "no credit yet";
  actor.OnCredit(Credit(6, 0, 0, 0), start_);
  actor.Suspend(start_);
  // A file where the run folder should be: the state's folder cannot be made.
  const std::filesystem::path not_a_folder = run_dir_ / "file";
  std::ofstream(not_a_folder) << "x";
  EXPECT_FALSE(SaveToRunFolder(not_a_folder, actor));
  EXPECT_FALSE(std::filesystem::exists(run_dir_ / "actor_state"));
}

}  // namespace
}  // namespace unthrottle::actors
