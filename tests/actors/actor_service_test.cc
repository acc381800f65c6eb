// The actor role over DDS against a replay and learner in miniature written here: they follow
// the run protocol's rules for one actor (credit allowance, request service, a weights
// version per update) so that the actor's side of the protocol can be checked step by step.

#include "actors/actor_service.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "common/role_context.h"
#include "proto/unthrottle/stats_keys.h"
#include "proto/wire/participant.h"
#include "proto/wire/pubsub.h"
#include "proto/wire/topics.h"
#include "tests/actors/policy_test_util.h"

namespace unthrottle::actors {
namespace {

using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;
using std::chrono::seconds;

std::string UniqueRunId() {
  static std::atomic<int> counter{0};
  return "test-actor-" + std::to_string(getpid()) + "-" + std::to_string(counter++);
}

wire::ParticipantOptions Options(const std::string& run_id, const std::string& sender) {
  wire::ParticipantOptions options;
  options.run_id = run_id;
  options.sender = sender;
  return options;
}

// The weights the fake learner publishes after `version` updates: the mean action tells
// which version acted (tanh(0.01 * version)), and the sample equals the mean (std e^-20).
msg::PolicyWeights WeightsFor(uint64_t version) {
  return HeadBiasWeights(/*obs_dim=*/2, /*act_dim=*/1, /*mu_bias=*/0.01f * version,
                         /*log_std_bias=*/-20.0f, version);
}

config::RunConfig LockstepConfig() {
  config::RunConfig config;
  config.set_run_id(UniqueRunId());
  config.set_seed(3);
  config.set_total_steps(40);
  config.mutable_env()->set_name("double_integrator");
  config.mutable_env()->set_max_episode_steps(7);
  config.mutable_env()->set_obs_dim(2);
  config.mutable_env()->set_act_dim(1);
  config.mutable_replay()->set_learning_starts(10);
  config.mutable_replay()->set_updates_per_step(1.0);
  config.mutable_replay()->set_max_step_lead(1);
  config.mutable_actor()->set_num_actors(1);
  config.mutable_actor()->set_envs_per_actor(1);
  config.mutable_actor()->set_max_weight_lag(0);
  // Never by size or age: only "before blocking" and "at episode end" send a batch.
  config.mutable_actor()->set_flush_transitions(1000000);
  config.mutable_actor()->set_flush_ms(1e6);
  return config;
}

// What the fake replay saw.
struct Record {
  std::vector<msg::TransitionBatch> batches;
  std::vector<uint64_t> credit_at_receipt;  // the largest max_actor_steps granted before it
  std::vector<msg::EpisodeSummary> episodes;
  uint64_t inserted = 0;
  bool finished = false;  // the actor's Run returned by itself (after the fake's STOP)
  std::exception_ptr actor_error;
};

// The replay, learner and launcher of one actor, with ups = 1: request k is served at
// inserted >= ls + k, the learner's update k publishes weights version k at once, the
// allowance is G = min(T, ls + served + 1 + L - 1), and once all T steps are in, Control STOP
// ends the run.
class MiniReplayLearner {
 public:
  MiniReplayLearner(wire::Participant& participant, const config::RunConfig& config)
      : config_(config),
        transitions_(participant, wire::kTransitionsTopic),
        episodes_(participant, wire::kEpisodesTopic),
        weights_(participant, wire::kWeightsTopic),
        credit_(participant, wire::kCreditTopic),
        control_(participant, wire::kControlTopic) {}

  // Serves until the actor's Run returns or `timeout` passes; `actor_done` says it returned.
  void Serve(Record& record, const std::atomic<bool>& actor_done, Clock::duration timeout) {
    const uint64_t ls = config_.replay().learning_starts();
    const uint64_t total = config_.total_steps();
    const uint64_t updates = total > ls ? total - ls : 0;
    weights_.Publish(WeightsFor(0));
    ASSERT_TRUE(wire::WaitForMatched(credit_, 1, seconds(10)));
    uint64_t served = 0;
    uint64_t granted = 0;
    auto publish_credit = [&] {
      granted = std::min(total, ls + served + config_.replay().max_step_lead());
      msg::Credit credit;
      credit.set_actor_id(0);
      credit.set_max_actor_steps(granted);
      credit.set_inserted_total(record.inserted);
      credit.set_actor_inserted(record.inserted);
      credit.set_budget_exhausted(granted == total);
      credit_.Publish(credit);
    };
    publish_credit();
    const Clock::time_point deadline = Clock::now() + timeout;
    Clock::time_point last_credit = Clock::now();
    auto insert = [&](const msg::TransitionBatch& batch) {
      record.batches.push_back(batch);
      record.credit_at_receipt.push_back(granted);
      record.inserted += batch.count();
      while (served < updates && record.inserted >= ls + served + 1) {
        ++served;
        weights_.Publish(WeightsFor(served));
      }
      publish_credit();
      if (record.inserted == total) {
        msg::Control stop;
        stop.set_command(msg::Control::COMMAND_STOP);
        stop.set_reason("run complete");
        control_.Publish(stop);
      }
    };
    while (!actor_done && Clock::now() < deadline) {
      while (auto episode = episodes_.Poll()) record.episodes.push_back(episode->message);
      if (auto batch = transitions_.Take(milliseconds(20))) {
        insert(batch->message);
      } else if (Clock::now() - last_credit > milliseconds(200)) {
        publish_credit();
        last_credit = Clock::now();
      }
    }
    // What the actor sent last may still be on its way when its Run returned.
    while (auto batch = transitions_.Take(milliseconds(100))) insert(batch->message);
    while (auto episode = episodes_.Take(milliseconds(100)))
      record.episodes.push_back(episode->message);
  }

 private:
  const config::RunConfig& config_;
  wire::Subscriber<msg::TransitionBatch> transitions_;
  wire::Subscriber<msg::EpisodeSummary> episodes_;
  wire::Publisher<msg::PolicyWeights> weights_;
  wire::Publisher<msg::Credit> credit_;
  wire::Publisher<msg::Control> control_;
};

// One actor against the fake, both on their own participants of a fresh run.
Record RunAgainstFake(const config::RunConfig& config, Clock::duration timeout = seconds(30)) {
  wire::Participant actor_participant(Options(config.run_id(), "actor/0"));
  wire::Participant fake_participant(Options(config.run_id(), "fake"));
  std::atomic<bool> stop{false};
  const RoleContext context{config, actor_participant, std::filesystem::temp_directory_path(),
                            stop};
  Record record;
  ActorService actor(context, /*actor_id=*/0);
  MiniReplayLearner fake(fake_participant, config);
  std::atomic<bool> done{false};
  std::thread thread([&] {
    try {
      actor.Run();
      record.finished = !stop;
    } catch (...) {
      record.actor_error = std::current_exception();
    }
    done = true;
  });
  fake.Serve(record, done, timeout);
  stop = true;
  thread.join();
  return record;
}

TEST(ActorServiceTest, LockstepActsWithExactlyTheRequiredPolicyAndNeverExceedsCredit) {
  const config::RunConfig config = LockstepConfig();
  const Record record = RunAgainstFake(config);
  if (record.actor_error) std::rethrow_exception(record.actor_error);
  ASSERT_TRUE(record.finished) << "Run returns at the STOP after the budget is exhausted";
  ASSERT_EQ(record.inserted, 40u);

  uint64_t n = 0;  // global index of the next transition
  for (size_t b = 0; b < record.batches.size(); ++b) {
    const msg::TransitionBatch& batch = record.batches[b];
    EXPECT_EQ(batch.actor_id(), 0u);
    EXPECT_EQ(batch.obs_dim(), 2u);
    EXPECT_EQ(batch.act_dim(), 1u);
    EXPECT_EQ(batch.actor_steps(), n + batch.count()) << "batch " << b;
    EXPECT_LE(batch.actor_steps(), record.credit_at_receipt[b]) << "batch " << b;
    for (uint32_t i = 0; i < batch.count(); ++i, ++n) {
      // Before step n + 1 the actor has sent n: required = max(0, n - ls), and under
      // lockstep the learner cannot be further.
      const uint64_t required = n > 10 ? n - 10 : 0;
      EXPECT_EQ(batch.policy_version(i), required) << "transition " << n;
      EXPECT_FLOAT_EQ(batch.mean_action(i), std::tanh(0.01f * required)) << "transition " << n;
      if (n < 10) {
        EXPECT_NE(batch.action(i), batch.mean_action(i)) << "warm-up is uniform, " << n;
      } else {
        EXPECT_NEAR(batch.action(i), batch.mean_action(i), 1e-6) << "policy sample, " << n;
      }
      EXPECT_EQ(batch.blame(i), 1.0f);
    }
  }
  // Batches end only at episode ends (7 steps) and before the actor blocks: first after
  // ls + 1 = 11 steps (the initial credit), then after every step.
  std::vector<uint32_t> counts;
  for (const auto& batch : record.batches) counts.push_back(batch.count());
  std::vector<uint32_t> expected = {7, 4};
  for (int i = 11; i < 40; ++i) expected.push_back(1);
  EXPECT_EQ(counts, expected);

  ASSERT_EQ(record.episodes.size(), 5u);  // 40 steps of 7-step episodes
  for (size_t e = 0; e < record.episodes.size(); ++e) {
    EXPECT_EQ(record.episodes[e].episode_id(), e);
    EXPECT_EQ(record.episodes[e].length(), 7u);
    EXPECT_DOUBLE_EQ(record.episodes[e].score(), -7.0);
    EXPECT_TRUE(record.episodes[e].truncated());
    EXPECT_EQ(record.episodes[e].total_steps(), 7 * (e + 1));
  }
}

TEST(ActorServiceTest, LockstepIsBitIdenticalAcrossRuns) {
  config::RunConfig config = LockstepConfig();
  const Record first = RunAgainstFake(config);
  config.set_run_id(UniqueRunId());
  const Record second = RunAgainstFake(config);
  ASSERT_EQ(first.inserted, 40u);
  auto counts = [](const Record& record) {
    std::string text;
    for (const auto& batch : record.batches) text += std::to_string(batch.count()) + " ";
    return text;
  };
  ASSERT_EQ(first.batches.size(), second.batches.size()) << counts(first) << "\n" << counts(second);
  for (size_t b = 0; b < first.batches.size(); ++b) {
    EXPECT_EQ(first.batches[b].SerializeAsString(), second.batches[b].SerializeAsString()) << b;
  }
}

TEST(ActorServiceTest, FreeRunningWithSeveralEnvironmentsStaysWithinCreditAndLag) {
  config::RunConfig config = LockstepConfig();
  config.set_total_steps(50);  // not a multiple of K: the last step takes fewer environments
  config.mutable_replay()->set_max_step_lead(2);  // below K: steps of fewer environments
  config.mutable_actor()->set_envs_per_actor(3);
  config.mutable_actor()->set_max_weight_lag(2);
  config.mutable_actor()->set_flush_transitions(1);
  const Record record = RunAgainstFake(config);
  if (record.actor_error) std::rethrow_exception(record.actor_error);
  ASSERT_TRUE(record.finished);
  ASSERT_EQ(record.inserted, 50u);
  uint64_t n = 0;
  std::vector<int> per_env(3, 0);
  for (size_t b = 0; b < record.batches.size(); ++b) {
    const msg::TransitionBatch& batch = record.batches[b];
    EXPECT_LE(batch.actor_steps(), record.credit_at_receipt[b]) << "batch " << b;
    for (uint32_t i = 0; i < batch.count(); ++i, ++n) {
      // At most K - 1 transitions of the same step were unsent when it was decided.
      const int64_t sent_before = std::max<int64_t>(0, static_cast<int64_t>(n) - 2);
      const int64_t required = std::max<int64_t>(0, sent_before - 10) - 2;
      EXPECT_GE(static_cast<int64_t>(batch.policy_version(i)), required) << "transition " << n;
      ++per_env[batch.env_index(i)];
    }
  }
  for (int count : per_env) EXPECT_GE(count, 16) << "round-robin shares the steps";
}

TEST(ActorServiceTest, ControlStopEndsRunWhileWaitingForCredit) {
  const config::RunConfig config = LockstepConfig();
  wire::Participant actor_participant(Options(config.run_id(), "actor/0"));
  wire::Participant fake(Options(config.run_id(), "fake"));
  std::atomic<bool> stop{false};
  const RoleContext context{config, actor_participant, std::filesystem::temp_directory_path(),
                            stop};
  ActorService actor(context, 0);
  wire::Subscriber<msg::TransitionBatch> transitions(fake, wire::kTransitionsTopic);
  wire::Publisher<msg::PolicyWeights> weights(fake, wire::kWeightsTopic);
  wire::Publisher<msg::Control> control(fake, wire::kControlTopic);
  weights.Publish(WeightsFor(0));
  std::atomic<bool> done{false};
  std::thread thread([&] {
    actor.Run();
    done = true;
  });
  ASSERT_TRUE(wire::WaitForMatched(control, 1, seconds(10)));
  std::this_thread::sleep_for(milliseconds(200));
  EXPECT_FALSE(done) << "no credit: the actor waits";
  msg::Control message;
  message.set_command(msg::Control::COMMAND_STOP);
  message.set_reason("test");
  control.Publish(message);
  const Clock::time_point deadline = Clock::now() + seconds(5);
  while (!done && Clock::now() < deadline) std::this_thread::sleep_for(milliseconds(10));
  EXPECT_TRUE(done) << "STOP ends Run";
  stop = true;
  thread.join();
  EXPECT_FALSE(transitions.Poll()) << "no step without credit";
}

TEST(ActorServiceTest, ContextStopEndsRunWhileWaitingForWeights) {
  const config::RunConfig config = LockstepConfig();
  wire::Participant participant(Options(config.run_id(), "actor/0"));
  std::atomic<bool> stop{false};
  const RoleContext context{config, participant, std::filesystem::temp_directory_path(), stop};
  ActorService actor(context, 0);
  std::atomic<bool> done{false};
  std::thread thread([&] {
    actor.Run();
    done = true;
  });
  std::this_thread::sleep_for(milliseconds(100));
  EXPECT_FALSE(done) << "no weights: the actor waits";
  stop = true;
  thread.join();
  EXPECT_TRUE(done);
}

TEST(ActorServiceTest, CountsAndSkipsWeightsOfOtherSpacesAndGoesOnWithTheRightOnes) {
  const config::RunConfig config = LockstepConfig();
  wire::Participant actor_participant(Options(config.run_id(), "actor/0"));
  wire::Participant fake_participant(Options(config.run_id(), "fake"));
  wire::Participant intruder(Options(config.run_id(), "intruder"));
  std::atomic<bool> stop{false};
  const RoleContext context{config, actor_participant, std::filesystem::temp_directory_path(),
                            stop};
  ActorService actor(context, /*actor_id=*/0);
  wire::Subscriber<msg::Stats> stats(fake_participant, wire::kStatsTopic);
  wire::Publisher<msg::PolicyWeights> bad(intruder, wire::kWeightsTopic);
  ASSERT_TRUE(wire::WaitForMatched(bad, 1, seconds(10)));
  Record record;
  std::atomic<bool> done{false};
  std::thread thread([&] {
    try {
      actor.Run();
      record.finished = !stop;
    } catch (...) {
      record.actor_error = std::current_exception();
    }
    done = true;
  });
  // Weights for 5 observations, taken before any good ones are there (the actor keeps only
  // the newest of what is queued).
  bad.Publish(HeadBiasWeights(/*obs_dim=*/5, /*act_dim=*/1, 0.0f, 0.0f));
  std::this_thread::sleep_for(milliseconds(500));
  MiniReplayLearner fake(fake_participant, config);
  fake.Serve(record, done, seconds(30));
  stop = true;
  thread.join();
  if (record.actor_error) std::rethrow_exception(record.actor_error);
  EXPECT_TRUE(record.finished);
  EXPECT_EQ(record.inserted, 40u);
  double rejected = -1;
  while (auto received = stats.Poll())
    if (received->sender == "actor/0") rejected = received->message.values().at("weights_rejected");
  EXPECT_EQ(rejected, 1);
}

// An actor on its own thread against a replay, learner and launcher that the test plays by
// hand: it publishes credit, weights and Control, and reads the batches and stats.
class HandPlayed {
 public:
  explicit HandPlayed(const config::RunConfig& config, ActorServiceOptions options = {})
      : config_(config),
        actor_participant_(Options(config.run_id(), "actor/0")),
        fake_(Options(config.run_id(), "fake")),
        context_{config_, actor_participant_, std::filesystem::temp_directory_path(), stop_},
        actor_(context_, 0, options),
        transitions_(fake_, wire::kTransitionsTopic),
        stats_(fake_, wire::kStatsTopic),
        weights_(fake_, wire::kWeightsTopic),
        credit_(fake_, wire::kCreditTopic),
        control_(fake_, wire::kControlTopic) {}
  ~HandPlayed() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
  }

  void Start() {
    EXPECT_TRUE(wire::WaitForMatched(credit_, 1, seconds(10)));
    EXPECT_TRUE(wire::WaitForMatched(control_, 1, seconds(10)));
    EXPECT_TRUE(wire::WaitForMatched(weights_, 1, seconds(10)));
    thread_ = std::thread([this] {
      try {
        actor_.Run();
      } catch (const std::exception& e) {
        error_ = e.what();
      }
      done_ = true;
    });
  }
  void Weights(uint64_t version) { weights_.Publish(WeightsFor(version)); }
  void Credit(uint64_t max_actor_steps, uint64_t actor_inserted, bool budget_exhausted) {
    msg::Credit credit;
    credit.set_actor_id(0);
    credit.set_max_actor_steps(max_actor_steps);
    credit.set_inserted_total(actor_inserted);
    credit.set_actor_inserted(actor_inserted);
    credit.set_collected_total(actor_inserted);
    credit.set_actor_collected(actor_inserted);
    credit.set_budget_exhausted(budget_exhausted);
    credit.set_replay_instance(1);
    credit_.Publish(credit);
  }
  void Stop() {
    msg::Control stop;
    stop.set_command(msg::Control::COMMAND_STOP);
    stop.set_reason("test");
    control_.Publish(stop);
  }
  // Takes batches until `transitions` of them arrived (at most `timeout`); all taken so far.
  const std::vector<msg::TransitionBatch>& AwaitTransitions(uint64_t transitions,
                                                            Clock::duration timeout) {
    const Clock::time_point deadline = Clock::now() + timeout;
    while (received_ < transitions && Clock::now() < deadline) {
      if (auto batch = transitions_.Take(milliseconds(20))) {
        received_ += batch->message.count();
        batches_.push_back(std::move(batch->message));
      }
    }
    return batches_;
  }
  // The latest value of `name` in the actor's stats within `timeout` that satisfies `done`.
  std::optional<double> AwaitStat(const char* name, const std::function<bool(double)>& done,
                                  Clock::duration timeout) {
    const Clock::time_point deadline = Clock::now() + timeout;
    while (Clock::now() < deadline) {
      auto stats = stats_.Take(milliseconds(20));
      if (!stats || stats->sender != "actor/0") continue;
      const auto found = stats->message.values().find(name);
      if (found != stats->message.values().end() && done(found->second)) return found->second;
    }
    return std::nullopt;
  }
  bool AwaitDone(Clock::duration timeout) {
    const Clock::time_point deadline = Clock::now() + timeout;
    while (!done_ && Clock::now() < deadline) std::this_thread::sleep_for(milliseconds(10));
    return done_;
  }
  const std::string& error() const { return error_; }

 private:
  const config::RunConfig config_;  // the role context refers to it
  wire::Participant actor_participant_;
  wire::Participant fake_;
  std::atomic<bool> stop_{false};
  const RoleContext context_;
  ActorService actor_;
  wire::Subscriber<msg::TransitionBatch> transitions_;
  wire::Subscriber<msg::Stats> stats_;
  wire::Publisher<msg::PolicyWeights> weights_;
  wire::Publisher<msg::Credit> credit_;
  wire::Publisher<msg::Control> control_;
  std::thread thread_;
  std::atomic<bool> done_{false};
  std::string error_;  // what Run threw
  std::vector<msg::TransitionBatch> batches_;
  uint64_t received_ = 0;
};

// Past learning_starts, and no weights lag to wait on: only credit paces the actor.
config::RunConfig CreditPacedConfig(int64_t total_steps) {
  config::RunConfig config = LockstepConfig();
  config.set_total_steps(total_steps);
  config.mutable_actor()->set_flush_transitions(1);
  config.mutable_actor()->set_max_weight_lag(1000);
  return config;
}

TEST(ActorServiceTest, RestartedActorContinuesFromWhatTheReplayHolds) {
  config::RunConfig config = LockstepConfig();
  config.set_total_steps(25);
  config.mutable_actor()->set_flush_transitions(1);
  config.mutable_actor()->set_max_weight_lag(5);  // version 10 serves up to 25 steps
  HandPlayed run(config);
  run.Start();
  // The replay holds 20 of this actor's steps: 10 updates are due, and 5 steps are left.
  run.Weights(10);
  run.Credit(/*max_actor_steps=*/25, /*actor_inserted=*/20, /*budget_exhausted=*/true);
  const std::vector<msg::TransitionBatch>& batches = run.AwaitTransitions(5, seconds(10));
  EXPECT_TRUE(run.AwaitStat(
      stats::kFinished, [](double v) { return v == 1; }, seconds(5)))
      << "the budget is exhausted once the 5 steps are taken";
  run.Stop();
  EXPECT_TRUE(run.AwaitDone(seconds(5))) << "STOP ends Run";
  EXPECT_EQ(run.error(), "");
  uint64_t count = 0, last_actor_steps = 0;
  for (const msg::TransitionBatch& batch : batches) {
    for (uint32_t i = 0; i < batch.count(); ++i) {
      EXPECT_EQ(batch.policy_version(i), 10u);
      EXPECT_NEAR(batch.action(i), batch.mean_action(i), 1e-6)
          << "past learning_starts: no warm-up";
    }
    count += batch.count();
    last_actor_steps = batch.actor_steps();
  }
  EXPECT_EQ(count, 5u);
  EXPECT_EQ(last_actor_steps, 25u);
}

TEST(ActorServiceTest, AFinishedActorWaitsForTheRunsEndAndStepsOnWithCreditHandedBackLater) {
  HandPlayed run(CreditPacedConfig(/*total_steps=*/40));
  run.Start();
  run.Weights(0);
  run.Credit(/*max_actor_steps=*/15, /*actor_inserted=*/0, /*budget_exhausted=*/true);
  EXPECT_EQ(run.AwaitTransitions(15, seconds(10)).back().actor_steps(), 15u);
  EXPECT_TRUE(run.AwaitStat(
      stats::kFinished, [](double v) { return v == 1; }, seconds(5)));
  EXPECT_FALSE(run.AwaitDone(milliseconds(300))) << "used up, the actor still waits";
  // Another actor was declared lost and its credit handed to this one.
  run.Credit(/*max_actor_steps=*/25, /*actor_inserted=*/15, /*budget_exhausted=*/true);
  const std::vector<msg::TransitionBatch>& batches = run.AwaitTransitions(25, seconds(10));
  EXPECT_EQ(batches.back().actor_steps(), 25u);
  EXPECT_EQ(batches.back().sent_before() + batches.back().count(), 25u);
  EXPECT_TRUE(run.AwaitStat(
      stats::kFinished, [](double v) { return v == 1; }, seconds(5)));
  run.Stop();
  EXPECT_TRUE(run.AwaitDone(seconds(5))) << "STOP ends Run";
  EXPECT_EQ(run.error(), "");
}

TEST(ActorServiceTest, ACreditTakenBackMakesTheActorStartOverFromWhatTheReplayHolds) {
  HandPlayed run(CreditPacedConfig(/*total_steps=*/100));
  run.Start();
  run.Weights(0);
  run.Credit(/*max_actor_steps=*/12, /*actor_inserted=*/0, /*budget_exhausted=*/false);
  ASSERT_EQ(run.AwaitTransitions(12, seconds(10)).back().actor_steps(), 12u);
  // The replay stored 4, declared the actor lost and cut its credit back to those 4, and then
  // granted 6 again: steps 5 to 12 are refused there.
  run.Credit(/*max_actor_steps=*/6, /*actor_inserted=*/4, /*budget_exhausted=*/false);
  EXPECT_EQ(run.AwaitStat(
                "started_over", [](double v) { return v == 1; }, seconds(5)),
            1);
  run.Credit(/*max_actor_steps=*/10, /*actor_inserted=*/4, /*budget_exhausted=*/false);
  const std::vector<msg::TransitionBatch>& batches = run.AwaitTransitions(12 + 6, seconds(10));
  // After the 12 first ones, the stream continues from the replay's 4, up to the credit of 10.
  uint64_t sent_before = 4;
  uint64_t again = 0;
  for (size_t b = 0; b < batches.size(); ++b) {
    if (b < 12) continue;
    EXPECT_EQ(batches[b].sent_before(), sent_before) << "batch " << b;
    sent_before += batches[b].count();
    again += batches[b].count();
    EXPECT_LE(batches[b].actor_steps(), 10u);
  }
  EXPECT_EQ(again, 6u);
  run.Stop();
  EXPECT_TRUE(run.AwaitDone(seconds(5)));
  EXPECT_EQ(run.error(), "");
}

TEST(ActorServiceTest, NoCreditForTheLostTimeEndsRunWithAnErrorNamingTheReplay) {
  ActorServiceOptions options;
  options.replay_lost_after = seconds(1);
  HandPlayed run(CreditPacedConfig(/*total_steps=*/100), options);
  run.Start();
  run.Weights(0);
  run.Credit(/*max_actor_steps=*/5, /*actor_inserted=*/0, /*budget_exhausted=*/false);
  ASSERT_EQ(run.AwaitTransitions(5, seconds(10)).size(), 5u);
  // Credit still coming keeps it waiting.
  for (int i = 0; i < 8; ++i) {
    std::this_thread::sleep_for(milliseconds(200));
    run.Credit(5, 5, false);
  }
  EXPECT_FALSE(run.AwaitDone(milliseconds(0)));
  // Then the replay falls silent.
  ASSERT_TRUE(run.AwaitDone(seconds(5)));
  EXPECT_NE(run.error().find("no credit from the replay for 1 s"), std::string::npos)
      << run.error();
  EXPECT_NE(run.error().find("taken for lost"), std::string::npos) << run.error();
}

TEST(ActorServiceTest, RejectsActorIdOutsideNumActors) {
  const config::RunConfig config = LockstepConfig();
  wire::Participant participant(Options(config.run_id(), "actor/1"));
  std::atomic<bool> stop{false};
  const RoleContext context{config, participant, std::filesystem::temp_directory_path(), stop};
  EXPECT_THROW(ActorService(context, /*actor_id=*/1), std::invalid_argument);
}

}  // namespace
}  // namespace unthrottle::actors
