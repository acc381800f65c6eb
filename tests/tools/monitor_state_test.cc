// The monitor's aggregation and rendering on messages built here: liveness (silence, restart,
// end of run), rates, lag, bypass diagnostics, the dashboard's text and the JSON lines.

#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>

#include "tools/monitor/counter_rate.h"
#include "tools/monitor/dashboard.h"
#include "tools/monitor/json_lines.h"
#include "tools/monitor/run_state.h"
#include "tools/monitor/sparkline.h"

namespace unthrottle::monitor {
namespace {

using std::chrono::milliseconds;

class RunStateTest : public ::testing::Test {
 protected:
  msg::Stats StatsOf(const std::string& role, std::map<std::string, double> values) {
    msg::Stats stats;
    stats.set_role(role);
    for (const auto& [name, value] : values) (*stats.mutable_values())[name] = value;
    return stats;
  }
  // Stats from `sender` at `at` after the start, with the sender's next sequence number.
  void Send(const std::string& sender, milliseconds at, std::map<std::string, double> values = {}) {
    state_.OnStats(sender, ++sequence_[sender], StatsOf(sender, std::move(values)), start_ + at);
  }
  // The folder of a run of 10000 steps with two actors at 0.5 updates per step.
  RunFolder TwoActors() {
    RunFolder folder;
    folder.run_id = "run-a";
    folder.dir = "runs/run-a";
    folder.config.emplace();
    folder.config->set_total_steps(10000);
    folder.config->mutable_actor()->set_num_actors(2);
    folder.config->mutable_replay()->set_updates_per_step(0.5);
    return folder;
  }

  const Clock::time_point start_ = Clock::now();
  RunState state_{"run-a", /*lost_after_s=*/3, start_};
  std::map<std::string, uint64_t> sequence_;
};

TEST_F(RunStateTest, RoleSilentLongerThanLostAfterIsLostAndBackWithItsNextStats) {
  Send("actor/0", milliseconds(0));
  state_.CheckLiveness(start_ + milliseconds(2900));
  EXPECT_TRUE(state_.TakeEvents().empty());
  EXPECT_EQ(state_.Snapshot(start_ + milliseconds(2900)).Role("actor/0")->liveness, Liveness::kUp);

  state_.CheckLiveness(start_ + milliseconds(3100));
  std::vector<LivenessEvent> events = state_.TakeEvents();
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0].sender, "actor/0");
  EXPECT_TRUE(events[0].lost);
  EXPECT_EQ(state_.Snapshot(start_ + milliseconds(3100)).Role("actor/0")->liveness,
            Liveness::kLost);
  // Lost once per silence, however often it is checked.
  state_.CheckLiveness(start_ + milliseconds(5000));
  EXPECT_TRUE(state_.TakeEvents().empty());

  Send("actor/0", milliseconds(6000));
  events = state_.TakeEvents();
  ASSERT_EQ(events.size(), 1u);
  EXPECT_FALSE(events[0].lost);
  const RoleView* actor = state_.Snapshot(start_ + milliseconds(6000)).Role("actor/0");
  EXPECT_EQ(actor->liveness, Liveness::kUp);
  EXPECT_EQ(actor->times_lost, 1);
}

TEST_F(RunStateTest, RestartedProcessIsReportedLostAndBackEvenWithoutASilence) {
  Send("actor/0", milliseconds(0));
  Send("actor/0", milliseconds(1000));
  Send("actor/0", milliseconds(2000));
  // A new writer numbers from 1 again.
  state_.OnStats("actor/0", 1, StatsOf("actor/0", {}), start_ + milliseconds(2500));
  const std::vector<LivenessEvent> events = state_.TakeEvents();
  ASSERT_EQ(events.size(), 2u);
  EXPECT_TRUE(events[0].lost);
  EXPECT_EQ(events[0].reason, "replaced by a new process");
  EXPECT_FALSE(events[1].lost);
  const RoleView* actor = state_.Snapshot(start_ + milliseconds(2500)).Role("actor/0");
  EXPECT_EQ(actor->liveness, Liveness::kUp);
  EXPECT_EQ(actor->times_lost, 1);
  EXPECT_EQ(actor->incarnations, 2);
}

TEST_F(RunStateTest, ConfiguredActorsNeverHeardFromAreMissingAndTheRunUnhealthy) {
  state_.SetFolder(TwoActors());
  EXPECT_EQ(state_.Snapshot(start_ + milliseconds(100)).Role("actor/1")->liveness,
            Liveness::kWaiting);
  for (const char* role : {"replay", "learner", "evaluator", "actor/0"})
    Send(role, milliseconds(3000));
  const RunSnapshot snapshot = state_.Snapshot(start_ + milliseconds(3100));
  ASSERT_NE(snapshot.Role("actor/1"), nullptr);
  EXPECT_EQ(snapshot.Role("actor/1")->liveness, Liveness::kMissing);
  EXPECT_FALSE(snapshot.Healthy());
  EXPECT_EQ(snapshot.actors.expected, 2);
  EXPECT_EQ(snapshot.actors.up, 1);

  Send("actor/1", milliseconds(3200));
  EXPECT_TRUE(state_.Snapshot(start_ + milliseconds(3300)).Healthy());
}

TEST_F(RunStateTest, WithoutConfigReplayLearnerEvaluatorAndOneActorAreExpected) {
  Send("replay", milliseconds(4000));
  const RunSnapshot snapshot = state_.Snapshot(start_ + milliseconds(4000));
  std::vector<std::string> missing;
  for (const RoleView& role : snapshot.roles)
    if (role.liveness == Liveness::kMissing) missing.push_back(role.sender);
  EXPECT_EQ(missing, (std::vector<std::string>{"learner", "evaluator", "actor/0"}));
}

TEST_F(RunStateTest, SilentRolesAfterTheFinalEvaluationAreStoppedNotLost) {
  Send("learner", milliseconds(0));
  msg::EvalResult final_result;
  final_result.set_final(true);
  final_result.set_env_step(10000);
  state_.OnEvalResult(final_result, start_ + milliseconds(100));
  state_.CheckLiveness(start_ + milliseconds(10000));
  EXPECT_TRUE(state_.TakeEvents().empty());
  const RunSnapshot snapshot = state_.Snapshot(start_ + milliseconds(10000));
  EXPECT_TRUE(snapshot.finished);
  EXPECT_EQ(snapshot.Role("learner")->liveness, Liveness::kStopped);
  EXPECT_TRUE(snapshot.Healthy());
}

TEST_F(RunStateTest, StopEndsTheRunAndANewProcessAfterItMeansTheRunWasResumed) {
  Send("replay", milliseconds(0));
  msg::Control stop;
  stop.set_command(msg::Control::COMMAND_STOP);
  state_.OnControl(stop, start_ + milliseconds(100));
  Send("replay", milliseconds(200));  // its last stats on the way out
  EXPECT_TRUE(state_.Snapshot(start_ + milliseconds(5000)).finished);
  EXPECT_EQ(state_.Snapshot(start_ + milliseconds(5000)).Role("replay")->liveness,
            Liveness::kStopped);

  state_.OnStats("replay", 1, StatsOf("replay", {}), start_ + milliseconds(9000));
  EXPECT_TRUE(state_.TakeEvents().empty());  // ended, not lost
  const RunSnapshot resumed = state_.Snapshot(start_ + milliseconds(9000));
  EXPECT_FALSE(resumed.finished);
  EXPECT_EQ(resumed.Role("replay")->liveness, Liveness::kUp);
}

TEST_F(RunStateTest, ReplayRatesProgressAndTimeLeftComeFromItsCounters) {
  state_.SetFolder(TwoActors());
  Send("replay", milliseconds(0), {{"inserted_total", 1000}, {"served", 500}});
  Send("replay", milliseconds(1000), {{"inserted_total", 1400}, {"served", 700}});
  Send("replay", milliseconds(2000),
       {{"inserted_total", 2000}, {"served", 1000}, {"measured_ratio", 0.5}});
  const RunSnapshot snapshot = state_.Snapshot(start_ + milliseconds(2000));
  EXPECT_DOUBLE_EQ(*snapshot.replay.inserts_per_s, 500);
  EXPECT_DOUBLE_EQ(*snapshot.replay.samples_per_s, 250);
  EXPECT_DOUBLE_EQ(*snapshot.replay.measured_ratio, 0.5);
  EXPECT_DOUBLE_EQ(*snapshot.replay.target_ratio, 0.5);
  EXPECT_EQ(snapshot.progress.env_steps, 2000u);
  EXPECT_DOUBLE_EQ(*snapshot.progress.fraction, 0.2);
  EXPECT_DOUBLE_EQ(*snapshot.progress.eta_s, 8000.0 / 500);
}

// The actors' steps lead the replay's (a driving actor holds transitions back, a batch is in
// flight): a rate over readings of both counters would count that difference as steps.
TEST_F(RunStateTest, ProgressRateCountsTheReplaysStepsAloneOnceItReports) {
  state_.SetFolder(TwoActors());
  Send("actor/0", milliseconds(0), {{"actor_steps", 5000}, {"steps_per_s", 200}});
  Send("actor/1", milliseconds(0), {{"actor_steps", 5000}, {"steps_per_s", 200}});
  EXPECT_FALSE(state_.Snapshot(start_ + milliseconds(0)).progress.steps_per_s);
  for (int second = 1; second <= 4; ++second) {
    Send("replay", milliseconds(1000 * second - 500), {{"collected_total", 9000 + 400 * second}});
    for (const char* actor : {"actor/0", "actor/1"})
      Send(actor, milliseconds(1000 * second),
           {{"actor_steps", 5000 + 200 * second}, {"steps_per_s", 200}});
  }
  const RunSnapshot snapshot = state_.Snapshot(start_ + milliseconds(4000));
  EXPECT_EQ(snapshot.progress.env_steps, 10600u);
  EXPECT_DOUBLE_EQ(*snapshot.progress.steps_per_s, 400);
  // The actors' own rates, summed: the same steps, over their last second.
  EXPECT_DOUBLE_EQ(snapshot.actors.steps_per_s, 400);
}

TEST_F(RunStateTest, ProgressRateComesFromTheActorsUntilAReplayReports) {
  Send("actor/0", milliseconds(0), {{"actor_steps", 100}});
  Send("actor/0", milliseconds(2000), {{"actor_steps", 700}});
  EXPECT_DOUBLE_EQ(*state_.Snapshot(start_ + milliseconds(2000)).progress.steps_per_s, 300);
}

// Without a replay's count, the steps are each actor's largest report (ActorStepTally, as the
// launcher counts): an episode's end may be newer than the last stats, and a restarted actor
// that reports fewer steps than its predecessor does not take progress back.
TEST_F(RunStateTest, StepsWithoutAReplayAreEachActorsLargestReportFromStatsOrEpisodes) {
  Send("actor/0", milliseconds(0), {{"actor_steps", 300}});
  Send("actor/1", milliseconds(0), {{"actor_steps", 200}});
  msg::EpisodeSummary episode;
  episode.set_actor_id(1);
  episode.set_total_steps(450);
  state_.OnEpisode(episode, start_ + milliseconds(500));
  EXPECT_EQ(state_.Snapshot(start_ + milliseconds(500)).progress.env_steps, 750u);

  state_.OnStats("actor/0", /*sequence=*/1, StatsOf("actor/0", {{"actor_steps", 100}}),
                 start_ + milliseconds(1000));
  EXPECT_EQ(state_.Snapshot(start_ + milliseconds(1000)).progress.env_steps, 750u);
}

TEST_F(RunStateTest, PolicyLagIsOverTheActorsThatAreUp) {
  Send("actor/0", milliseconds(0), {{"policy_lag", 9}});
  Send("actor/1", milliseconds(3000), {{"policy_lag", 1}, {"steps_per_s", 100}});
  Send("actor/2", milliseconds(3000), {{"policy_lag", 4}, {"steps_per_s", 50}});
  const RunSnapshot snapshot = state_.Snapshot(start_ + milliseconds(3500));
  EXPECT_EQ(snapshot.actors.up, 2);  // actor/0 has been silent for 3.5 s
  EXPECT_DOUBLE_EQ(*snapshot.actors.lag_min, 1);
  EXPECT_DOUBLE_EQ(*snapshot.actors.lag_mean, 2.5);
  EXPECT_DOUBLE_EQ(*snapshot.actors.lag_max, 4);
  EXPECT_DOUBLE_EQ(snapshot.actors.steps_per_s, 150);
}

TEST_F(RunStateTest, BypassDiagnosticsAreGroupedByActionDimension) {
  Send("learner", milliseconds(0),
       {{"sat_frac/0", 0.25},
        {"sat_frac/1", 0.5},
        {"mask_frac/1", 0.125},
        {"w_abs/1", 2},
        {"bypass_grad_ratio", 0.75},
        {"alpha", 0.1},
        {"critic_loss", 3}});
  const RunSnapshot snapshot = state_.Snapshot(start_);
  ASSERT_EQ(snapshot.bypass.size(), 2u);
  EXPECT_EQ(snapshot.bypass[0].dim, 0);
  EXPECT_DOUBLE_EQ(*snapshot.bypass[0].sat_frac, 0.25);
  EXPECT_FALSE(snapshot.bypass[0].mask_frac);
  EXPECT_DOUBLE_EQ(*snapshot.bypass[1].mask_frac, 0.125);
  EXPECT_DOUBLE_EQ(*snapshot.bypass[1].w_abs, 2);
  EXPECT_DOUBLE_EQ(*snapshot.bypass_grad_ratio, 0.75);
  EXPECT_DOUBLE_EQ(*snapshot.learner.alpha, 0.1);
  EXPECT_DOUBLE_EQ(*snapshot.learner.critic_loss, 3);
}

TEST_F(RunStateTest, ValueLeftOutOfAMessageKeepsItsLastUntilTheSenderRestarts) {
  Send("learner", milliseconds(0), {{"updates", 10}, {"critic_loss", 2.5}});
  Send("learner", milliseconds(1000), {{"updates", 10}});  // no updates in that second
  EXPECT_DOUBLE_EQ(*state_.Snapshot(start_ + milliseconds(1000)).learner.critic_loss, 2.5);
  state_.OnStats("learner", 1, StatsOf("learner", {{"updates", 0}}), start_ + milliseconds(2000));
  EXPECT_FALSE(state_.Snapshot(start_ + milliseconds(2000)).learner.critic_loss);
}

TEST_F(RunStateTest, RejectedAndGapCountersAreSummedOverRoles) {
  Send("replay", milliseconds(0), {{"rejected_batches", 2}, {"transitions_gaps", 1}});
  Send("learner", milliseconds(0), {{"rejected_batches", 1}, {"batch_gaps", 4}});
  Send("actor/0", milliseconds(0), {{"credit_gaps", 3}});
  const RunSnapshot snapshot = state_.Snapshot(start_);
  EXPECT_DOUBLE_EQ(snapshot.integrity.rejected, 3);
  EXPECT_DOUBLE_EQ(snapshot.integrity.gaps, 8);
}

TEST_F(RunStateTest, EvaluationCurveIsOrderedByStepAndEpisodesKeepTheirReturns) {
  for (uint64_t step : {800u, 400u}) {
    msg::EvalResult result;
    result.set_env_step(step);
    (*result.mutable_metrics())["return"] = step / 100.0;
    (*result.mutable_metrics())["reach_rate"] = 0.5;
    state_.OnEvalResult(result, start_);
  }
  msg::EpisodeSummary episode;
  episode.set_train_return(-7.5);
  state_.OnEpisode(episode, start_);
  const RunSnapshot snapshot = state_.Snapshot(start_);
  EXPECT_EQ(snapshot.curve_metric, "return");
  ASSERT_EQ(snapshot.curve.size(), 2u);
  EXPECT_EQ(snapshot.curve[0].env_step, 400u);
  EXPECT_DOUBLE_EQ(snapshot.curve[1].value, 8);
  EXPECT_EQ(snapshot.recent_returns, std::vector<double>{-7.5});
}

TEST(CounterRate, RestartsWhenTheCounterGoesDown) {
  CounterRate rate(/*window_s=*/5);
  EXPECT_FALSE(rate.PerSecond());
  rate.Add(0, 100);
  rate.Add(1, 300);
  EXPECT_DOUBLE_EQ(*rate.PerSecond(), 200);
  rate.Add(2, 10);  // its sender restarted
  EXPECT_FALSE(rate.PerSecond());
  rate.Add(4, 110);
  EXPECT_DOUBLE_EQ(*rate.PerSecond(), 50);
}

TEST(CounterRate, ForgetsReadingsOlderThanItsWindow) {
  CounterRate rate(/*window_s=*/2);
  rate.Add(0, 0);
  rate.Add(10, 1000);
  rate.Add(11, 1100);
  rate.Add(12, 1200);
  EXPECT_DOUBLE_EQ(*rate.PerSecond(), 100);
}

TEST(Sparkline, ScalesFromLowestToFullBlockAndKeepsTheLastValues) {
  EXPECT_EQ(Sparkline({0, 7, 14}, 10), "\u2581\u2585\u2588");
  EXPECT_EQ(Sparkline({100, 0, 1}, 2), "\u2581\u2588");
  EXPECT_EQ(Sparkline({3, 3}, 10), "\u2584\u2584");
  EXPECT_EQ(Sparkline({}, 10), "");
}

TEST(Dashboard, ShowsEveryRoleWithItsStateAndTheRunsNumbers) {
  const Clock::time_point start = Clock::now();
  RunState state("run-a", /*lost_after_s=*/3, start);
  msg::Stats replay;
  (*replay.mutable_values())["size"] = 1234;
  (*replay.mutable_values())["measured_ratio"] = 0.5;
  state.OnStats("replay", 1, replay, start);
  msg::Stats actor;
  (*actor.mutable_values())["policy_lag"] = 2;
  state.OnStats("actor/0", 1, actor, start);
  state.OnStats("learner", 1, msg::Stats(), start + std::chrono::seconds(5));
  state.CheckLiveness(start + std::chrono::seconds(5));
  const std::string text =
      RenderRun(state.Snapshot(start + std::chrono::seconds(5)), DashboardStyle());
  EXPECT_NE(text.find("run run-a"), std::string::npos) << text;
  EXPECT_NE(text.find("size 1234"), std::string::npos) << text;
  EXPECT_NE(text.find("ratio 0.500"), std::string::npos) << text;
  for (const char* row : {"replay     LOST", "learner    up", "evaluator  missing",
                          "actor/0    LOST", "actor/0 lost (silent for 5.0 s)"})
    EXPECT_NE(text.find(row), std::string::npos) << row << " in\n" << text;
  EXPECT_EQ(text.find("\033["), std::string::npos) << "colour without DashboardStyle.color";
}

TEST(Dashboard, InPlaceFrameClearsEachLineAndTheRest) {
  EXPECT_EQ(InPlaceFrame("a\nb\n", /*first=*/false), "\033[Ha\033[K\nb\033[K\n\033[J");
  EXPECT_EQ(InPlaceFrame("a\n", /*first=*/true).rfind("\033[2J", 0), 0u);
}

TEST(JsonLines, MessageLineParsesBackIntoItsMessage) {
  msg::EvalResult result;
  result.set_env_step(1ull << 40);
  result.set_final(true);
  (*result.mutable_metrics())["return"] = -1.5;
  const std::string line = MessageLine("run-a", "eval_results", "evaluator\"x", 7, result);

  google::protobuf::Struct object;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(line, &object).ok()) << line;
  const auto& fields = object.fields();
  EXPECT_EQ(fields.at("run_id").string_value(), "run-a");
  EXPECT_EQ(fields.at("topic").string_value(), "eval_results");
  EXPECT_EQ(fields.at("sender").string_value(), "evaluator\"x");
  EXPECT_EQ(fields.at("sequence").number_value(), 7);
  std::string body;
  ASSERT_TRUE(google::protobuf::util::MessageToJsonString(fields.at("message"), &body).ok());
  msg::EvalResult parsed;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(body, &parsed).ok()) << body;
  EXPECT_EQ(parsed.env_step(), 1ull << 40);
  EXPECT_TRUE(parsed.final());
  EXPECT_EQ(parsed.metrics().at("return"), -1.5);
}

TEST(JsonLines, EventLineNamesTheVerdict) {
  const std::string line = EventLine("run-a", LivenessEvent{"actor/1", true, "silent for 3.1 s"});
  EXPECT_EQ(line,
            "{\"run_id\":\"run-a\",\"event\":\"lost\",\"sender\":\"actor/1\","
            "\"reason\":\"silent for 3.1 s\"}");
}

}  // namespace
}  // namespace unthrottle::monitor
