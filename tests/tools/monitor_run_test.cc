// The monitor against real runs (deploy::LaunchRun on a thread, stopped by its interrupt flag
// once the test has seen enough): the --once health check and its rates, the --json stream,
// an actor killed in process mode shown lost and back, and run isolation.

#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <set>
#include <sstream>
#include <thread>

#include "deploy/launcher.h"
#include "tests/deploy/run_test_util.h"
#include "tools/monitor/dashboard.h"
#include "tools/monitor/monitor.h"

namespace unthrottle::monitor {
namespace {

namespace fs = std::filesystem;
using deploy::testing::TempDir;
using std::chrono::seconds;

// Free-running toy runs with a budget no test reaches (a few minutes of running): the test
// ends them.
config::RunConfig EndlessRun(const std::string& name, const std::string& mode, int actors) {
  config::RunConfig config = deploy::testing::SmallToyRun(/*seed=*/5, 300'000, mode);
  config.set_run_id("monitor-" + name + "-" + std::to_string(getpid()));
  config.mutable_actor()->set_num_actors(actors);
  config.mutable_actor()->set_max_weight_lag(8);
  config.mutable_actor()->set_flush_transitions(8);
  config.mutable_replay()->set_max_step_lead(32);
  config.mutable_replay()->set_updates_per_step(0.5);
  config.mutable_eval()->set_eval_every(2000);
  config.mutable_eval()->set_eval_at_start(true);
  return config;
}

// A run on its own thread; interrupted and joined when the test is done with it.
class BackgroundRun {
 public:
  BackgroundRun(const config::RunConfig& config, const fs::path& run_dir) {
    options_.config = config;
    options_.run_dir = run_dir;
    options_.interrupt = &interrupt_;
    options_.on_progress = [this](const deploy::RunProgress& progress) {
      env_steps_ = progress.env_steps;
    };
    thread_ = std::thread([this] {
      try {
        deploy::LaunchRun(options_);
      } catch (const std::exception& error) {
        failure_ = error.what();
      }
    });
  }
  ~BackgroundRun() {
    interrupt_ = true;
    thread_.join();
    EXPECT_EQ(failure_, "") << "the run failed";
  }
  // Waits until the actors have collected `steps` (episodes report them); false on timeout.
  bool WaitForSteps(uint64_t steps, seconds timeout) {
    const auto deadline = Clock::now() + timeout;
    while (env_steps_ < steps) {
      if (Clock::now() > deadline || !failure_.empty()) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return true;
  }

 private:
  deploy::LaunchOptions options_;
  std::atomic<bool> interrupt_{false};
  std::atomic<uint64_t> env_steps_{0};
  std::string failure_;
  std::thread thread_;
};

// Polls `monitor` until `done` says so or `timeout` passes; false on timeout.
bool PollUntil(Monitor& monitor, seconds timeout, const std::function<bool()>& done,
               const RunMessageSink& sink = nullptr) {
  const auto deadline = Clock::now() + timeout;
  std::ostringstream warnings;
  for (;;) {
    const Clock::time_point now = Clock::now();
    monitor.Refresh(now, warnings);
    monitor.Poll(now, sink);
    if (done()) return true;
    if (now > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
}

// The pid of the process of actor `id` of the run in `run_dir`, or -1.
pid_t FindActor(const fs::path& run_dir, int id) {
  for (const auto& entry : fs::directory_iterator("/proc")) {
    const std::string name = entry.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::ifstream in(entry.path() / "cmdline");
    std::string arg;
    std::vector<std::string> args;
    while (std::getline(in, arg, '\0')) args.push_back(arg);
    if (args.empty() || args[0].find("unthrottle-actor") == std::string::npos) continue;
    bool ours = false, right_id = false;
    for (size_t i = 0; i + 1 < args.size(); ++i) {
      if (args[i] == "--run-dir" && args[i + 1] == run_dir.string()) ours = true;
      if (args[i] == "--actor-id" && args[i + 1] == std::to_string(id)) right_id = true;
    }
    if (ours && right_id) return static_cast<pid_t>(std::stol(name));
  }
  return -1;
}

class MonitorOfARun : public ::testing::Test {
 protected:
  void SetUp() override {
    config_ = EndlessRun("embedded", "embedded", /*actors=*/2);
    run_dir_ = dir_.path() / "runs" / config_.run_id();
    run_ = std::make_unique<BackgroundRun>(config_, run_dir_);
    // Past learning_starts, so the learner trains and reports losses.
    ASSERT_TRUE(run_->WaitForSteps(1000, seconds(60)));
  }
  void TearDown() override { run_.reset(); }

  TempDir dir_{"monitor-run"};
  config::RunConfig config_;
  fs::path run_dir_;
  std::unique_ptr<BackgroundRun> run_;
};

TEST_F(MonitorOfARun, OnceReportsEveryRoleUpWithPlausibleRates) {
  MonitorOptions options;
  options.run_dirs = {run_dir_.string()};
  options.once = true;
  options.wait_s = 10;
  std::ostringstream out;
  const std::atomic<bool> never{false};
  EXPECT_EQ(RunMonitor(options, out, /*terminal=*/false, never), kMonitorHealthy) << out.str();
  const std::string text = out.str();
  for (const char* row : {"replay     up", "learner    up", "evaluator  up", "actor/0    up",
                          "actor/1    up", "inserts/s", "updates/s", "steps/s", "target 0.500"})
    EXPECT_NE(text.find(row), std::string::npos) << row << " in\n" << text;

  // The numbers behind the text.
  Monitor monitor(options, Clock::now());
  ASSERT_TRUE(PollUntil(monitor, seconds(15), [&] {
    return monitor.Settled(Clock::now()) && monitor.Snapshots(Clock::now())[0].replay.inserts_per_s;
  }));
  const RunSnapshot run = monitor.Snapshots(Clock::now())[0];
  EXPECT_TRUE(run.Healthy());
  EXPECT_EQ(run.actors.up, 2);
  const double inserts = run.replay.inserts_per_s.value_or(0);
  EXPECT_GT(inserts, 10);
  // Three views of one flow: what the actors step, what the replay inserts and serves, what
  // the learner applies (at half an update per step).
  EXPECT_NEAR(run.actors.steps_per_s, inserts, 0.5 * inserts);
  EXPECT_NEAR(run.replay.samples_per_s.value_or(0), 0.5 * inserts, 0.5 * inserts);
  EXPECT_NEAR(run.learner.updates_per_s.value_or(0), 0.5 * inserts, 0.5 * inserts);
  EXPECT_NEAR(run.replay.measured_ratio.value_or(0), 0.5, 0.1);
  EXPECT_DOUBLE_EQ(run.replay.target_ratio.value_or(0), 0.5);
  ASSERT_TRUE(run.actors.lag_max);
  EXPECT_LE(*run.actors.lag_max, 8 + 8);  // max_weight_lag, plus what one flush can add
  EXPECT_TRUE(run.learner.critic_loss);
  EXPECT_TRUE(run.learner.alpha);
  EXPECT_FALSE(run.bypass.empty());  // double_integrator has one action dimension
  EXPECT_GT(run.progress.env_steps, 1000u);
  EXPECT_EQ(run.progress.total_steps.value_or(0), 300'000u);
  EXPECT_TRUE(run.progress.eta_s);
  EXPECT_EQ(run.integrity.rejected, 0);
  EXPECT_EQ(run.integrity.gaps, 0);
}

TEST_F(MonitorOfARun, JsonLinesParseBackIntoTheMessagesOfTheirTopics) {
  MonitorOptions options;
  options.run_ids = {config_.run_id()};
  options.runs_dirs = {};
  options.json = true;
  options.duration_s = 3.5;
  std::ostringstream out;
  const std::atomic<bool> never{false};
  ASSERT_EQ(RunMonitor(options, out, /*terminal=*/false, never), kMonitorHealthy);

  std::set<std::string> stats_senders;
  int episodes = 0;
  std::istringstream lines(out.str());
  for (std::string line; std::getline(lines, line);) {
    google::protobuf::Struct object;
    ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(line, &object).ok()) << line;
    const auto& fields = object.fields();
    EXPECT_EQ(fields.at("run_id").string_value(), config_.run_id());
    if (fields.count("event")) continue;
    const std::string topic = fields.at("topic").string_value();
    const std::string sender = fields.at("sender").string_value();
    EXPECT_GT(fields.at("sequence").number_value(), 0) << line;
    std::string body;
    ASSERT_TRUE(google::protobuf::util::MessageToJsonString(fields.at("message"), &body).ok());
    if (topic == "stats") {
      msg::Stats stats;
      ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(body, &stats).ok()) << line;
      EXPECT_EQ(stats.role(), sender);
      EXPECT_FALSE(stats.values().empty()) << line;
      if (sender == "replay") {
        EXPECT_TRUE(stats.values().count("inserted_total")) << line;
      }
      if (sender == "learner") {
        EXPECT_TRUE(stats.values().count("updates_per_s")) << line;
      }
      stats_senders.insert(sender);
    } else if (topic == "episodes") {
      msg::EpisodeSummary episode;
      ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(body, &episode).ok()) << line;
      EXPECT_GT(episode.length(), 0u) << line;
      EXPECT_LT(episode.actor_id(), 2u) << line;
      ++episodes;
    } else if (topic == "eval_results") {
      msg::EvalResult result;
      ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(body, &result).ok()) << line;
      EXPECT_TRUE(result.metrics().count("return")) << line;
    } else {
      EXPECT_EQ(topic, "control") << line;
    }
  }
  EXPECT_EQ(stats_senders,
            (std::set<std::string>{"actor/0", "actor/1", "evaluator", "learner", "replay"}));
  EXPECT_GT(episodes, 0);
}

TEST(MonitorIsolation, AMonitorOfOneRunSeesNothingOfAnother) {
  TempDir dir("monitor-isolation");
  const config::RunConfig one = EndlessRun("one", "embedded", /*actors=*/1);
  const config::RunConfig two = EndlessRun("two", "embedded", /*actors=*/2);
  BackgroundRun run_one(one, dir.path() / "one");
  BackgroundRun run_two(two, dir.path() / "two");
  ASSERT_TRUE(run_one.WaitForSteps(200, seconds(60)));
  ASSERT_TRUE(run_two.WaitForSteps(200, seconds(60)));

  auto watch = [](const config::RunConfig& config) {
    MonitorOptions options;
    options.run_ids = {config.run_id()};
    options.runs_dirs = {};
    return options;
  };
  Monitor monitor_one(watch(one), Clock::now());
  Monitor monitor_two(watch(two), Clock::now());
  std::set<std::string> senders_one, senders_two, run_ids_one;
  std::set<uint32_t> actors_one;
  const RunMessageSink record_one = [&](const std::string& run_id, const std::string& topic,
                                        const std::string& sender, uint64_t,
                                        const google::protobuf::Message& message) {
    run_ids_one.insert(run_id);
    senders_one.insert(sender);
    if (topic == "episodes")
      actors_one.insert(static_cast<const msg::EpisodeSummary&>(message).actor_id());
  };
  const RunMessageSink record_two =
      [&](const std::string&, const std::string&, const std::string& sender, uint64_t,
          const google::protobuf::Message&) { senders_two.insert(sender); };
  // Three stats rounds at least, whatever arrives sooner.
  const auto started = Clock::now();
  const auto deadline = started + seconds(20);
  std::ostringstream warnings;
  while (!(senders_two.count("actor/1") && senders_one.count("actor/0") &&
           senders_one.count("replay") && Clock::now() - started > seconds(3)) &&
         Clock::now() < deadline) {
    const Clock::time_point now = Clock::now();
    for (Monitor* monitor : {&monitor_one, &monitor_two}) monitor->Refresh(now, warnings);
    monitor_one.Poll(now, record_one);
    monitor_two.Poll(now, record_two);
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  // Both runs are visible to their own monitors...
  ASSERT_TRUE(senders_two.count("actor/1")) << "run two's monitor never saw its second actor";
  ASSERT_TRUE(senders_one.count("actor/0"));
  // ...and run one's shows nothing of run two, whose roles have the same names but which has
  // a second actor.
  EXPECT_EQ(run_ids_one, std::set<std::string>{one.run_id()});
  EXPECT_FALSE(senders_one.count("actor/1"));
  EXPECT_EQ(actors_one, std::set<uint32_t>{0});
  const RunSnapshot snapshot = monitor_one.Snapshots(Clock::now())[0];
  EXPECT_EQ(snapshot.Role("actor/1"), nullptr);
  EXPECT_EQ(snapshot.actors.expected, 1);
}

TEST(MonitorProcessMode, KilledActorIsShownLostAndBackWhenTheLauncherRestartsIt) {
  TempDir dir("monitor-kill");
  const config::RunConfig config = EndlessRun("kill", "process", /*actors=*/2);
  const fs::path run_dir = dir.path() / "run";
  BackgroundRun run(config, run_dir);
  ASSERT_TRUE(run.WaitForSteps(500, seconds(60)));

  MonitorOptions options;
  options.run_dirs = {run_dir.string()};
  Monitor monitor(options, Clock::now());
  auto actor = [&]() -> std::optional<RoleView> {
    const RunSnapshot run = monitor.Snapshots(Clock::now())[0];
    const RoleView* role = run.Role("actor/1");
    return role ? std::optional<RoleView>(*role) : std::nullopt;
  };
  ASSERT_TRUE(PollUntil(monitor, seconds(20), [&] {
    const auto role = actor();
    return role && role->liveness == Liveness::kUp && role->stats_received >= 2;
  }));
  monitor.TakeEvents();

  const pid_t victim = FindActor(run_dir, 1);
  ASSERT_GT(victim, 0) << "no process for actor/1 of " << run_dir;
  ASSERT_EQ(kill(victim, SIGKILL), 0);

  std::vector<LivenessEvent> events;
  std::string while_lost;
  auto collect = [&] {
    for (auto& [run_id, event] : monitor.TakeEvents())
      if (event.sender == "actor/1") events.push_back(event);
  };
  ASSERT_TRUE(PollUntil(monitor, seconds(30), [&] {
    collect();
    const auto role = actor();
    if (role && role->liveness == Liveness::kLost && while_lost.empty())
      while_lost = RenderRun(monitor.Snapshots(Clock::now())[0], DashboardStyle());
    return !events.empty() && events.front().lost;
  })) << "actor/1 was never reported lost";
  ASSERT_TRUE(PollUntil(monitor, seconds(30), [&] {
    collect();
    const auto role = actor();
    return role && role->liveness == Liveness::kUp && role->incarnations == 2;
  })) << "actor/1 never came back";
  collect();
  ASSERT_GE(events.size(), 2u);
  std::printf("actor/1 lost: %s; back: %s\n", events[0].reason.c_str(), events[1].reason.c_str());
  EXPECT_TRUE(events[0].lost);
  EXPECT_FALSE(events[1].lost) << events[1].reason;
  EXPECT_EQ(actor()->times_lost, 1);
  if (!while_lost.empty()) {
    EXPECT_NE(while_lost.find("actor/1    LOST"), std::string::npos) << while_lost;
  }
  // The other actor was never lost.
  const RunSnapshot after = monitor.Snapshots(Clock::now())[0];
  ASSERT_NE(after.Role("actor/0"), nullptr);
  EXPECT_EQ(after.Role("actor/0")->times_lost, 0);
}

}  // namespace
}  // namespace unthrottle::monitor
