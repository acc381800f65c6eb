// The unthrottle-replay executable: snapshot on request, SIGKILL, --restore, SIGTERM.

#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <thread>

#include "common/run_config.h"
#include "replay/replay_core.h"
#include "replay/snapshot.h"
#include "tests/replay/fake_roles.h"
#include "tests/replay/test_data.h"

namespace unthrottle::replay {
namespace {

namespace fs = std::filesystem;
using test_data::ExpectSameTable;
using test_data::FakeActor;
using test_data::FakeLauncher;
using test_data::FakeLearner;
using test_data::MakeBatch;
using test_data::MakeConfig;
using test_data::seconds;

// One unthrottle-replay process, its output in <run_dir>/<log>.
class ReplayProcess {
 public:
  ReplayProcess(const fs::path& config, const fs::path& run_dir, bool restore,
                const std::string& log) {
    std::vector<std::string> args{REPLAY_EXECUTABLE, "--config", config.string(), "--run-dir",
                                  run_dir.string()};
    if (restore) args.push_back("--restore");
    const std::string log_path = (run_dir / log).string();
    pid_ = ::fork();
    if (pid_ == 0) {
      const int fd = ::open(log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (fd >= 0) {
        ::dup2(fd, STDOUT_FILENO);
        ::dup2(fd, STDERR_FILENO);
      }
      std::vector<char*> argv;
      for (std::string& arg : args) argv.push_back(arg.data());
      argv.push_back(nullptr);
      ::execv(argv[0], argv.data());
      ::_exit(127);
    }
  }
  ~ReplayProcess() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
  }

  // Sends `signal` and returns the exit status (or 128 + signal when killed), -1 if it did
  // not end within 10 s.
  int Signal(int signal) {
    ::kill(pid_, signal);
    const auto deadline = test_data::Clock::now() + seconds(10);
    while (test_data::Clock::now() < deadline) {
      int status = 0;
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return -1;
  }

 private:
  pid_t pid_ = -1;
};

std::string Log(const fs::path& path) {
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// Sends steps first..last of actor 0 in batches of up to four, to the process and to
// `reference` alike.
void SendSteps(FakeActor& actor, ReplayCore& reference, uint64_t first, uint64_t last) {
  for (uint64_t step = first; step <= last; step += 4) {
    const uint32_t count = static_cast<uint32_t>(std::min<uint64_t>(4, last - step + 1));
    const msg::TransitionBatch batch = MakeBatch(/*actor=*/0, step, count);
    actor.Send(batch);
    ASSERT_EQ(reference.Admit(batch).admission, Admission::kInserted);
  }
}

TEST(ReplayProcessTest, SnapshotKillRestoreGivesBackTheSnapshottedTable) {
  const fs::path run_dir =
      fs::temp_directory_path() / ("replay_process_test_" + std::to_string(::getpid()));
  fs::remove_all(run_dir);
  fs::create_directories(run_dir);
  // A ring of 32 that has wrapped by the snapshot; learning starts after 50 steps.
  config::RunConfig config = MakeConfig(/*capacity=*/32, /*learning_starts=*/50,
                                        /*updates_per_step=*/1.0, /*max_step_lead=*/1,
                                        /*total_steps=*/200);
  config.set_run_id(test_data::UniqueRunId("process"));
  const fs::path config_path = run_dir / "config.txtpb";
  std::ofstream(config_path) << FormatRunConfig(config);
  const fs::path snapshots = SnapshotsDir(run_dir);
  ReplayCore reference(config);

  {
    ReplayProcess replay(config_path, run_dir, /*restore=*/false, "replay-1.log");
    FakeActor actor(config.run_id(), /*actor_id=*/0);
    FakeLauncher launcher(config.run_id());
    ASSERT_TRUE(actor.WaitForReplay(seconds(20))) << Log(run_dir / "replay-1.log");
    ASSERT_TRUE(launcher.WaitForReplay(seconds(20)));
    SendSteps(actor, reference, 1, 40);
    ASSERT_TRUE(actor.AwaitCredit([](const msg::Credit& c) { return c.actor_inserted() == 40; },
                                  seconds(10)));
    launcher.Send(msg::Control::COMMAND_SNAPSHOT);
    ASSERT_TRUE(launcher.AwaitStats(
        [](const msg::Stats& s) { return s.values().at("snapshots") == 1; }, seconds(10)));
    // Steps after the snapshot die with the process.
    ReplayCore unsaved = reference;
    SendSteps(actor, unsaved, 41, 44);
    ASSERT_TRUE(actor.AwaitCredit([](const msg::Credit& c) { return c.actor_inserted() == 44; },
                                  seconds(10)));
    EXPECT_EQ(replay.Signal(SIGKILL), 128 + SIGKILL);
  }
  const std::vector<fs::path> complete = CompleteSnapshots(snapshots);
  ASSERT_EQ(complete.size(), 1u);
  ExpectSameTable(reference.table(), LoadSnapshot(complete[0], config).table());

  {
    ReplayProcess replay(config_path, run_dir, /*restore=*/true, "replay-2.log");
    FakeActor actor(config.run_id(), /*actor_id=*/0);
    FakeLearner learner(config.run_id());
    ASSERT_TRUE(actor.WaitForReplay(seconds(20))) << Log(run_dir / "replay-2.log");
    ASSERT_TRUE(learner.WaitForReplay(seconds(20)));
    // The restored replay says where it stands: 40 steps, as in the snapshot.
    const auto credit =
        actor.AwaitCredit([](const msg::Credit& c) { return c.inserted_total() > 0; }, seconds(10));
    ASSERT_TRUE(credit) << Log(run_dir / "replay-2.log");
    EXPECT_EQ(credit->actor_inserted(), 40u);
    EXPECT_EQ(credit->max_actor_steps(), 51u);

    // A relaunched actor resumes from the credit: steps 41.. again (41..44 died with the
    // killed process).
    SendSteps(actor, reference, 41, 51);
    learner.Request(/*index=*/1, /*batch_size=*/16);
    msg::SampleRequest request;
    request.set_request_index(1);
    request.set_batch_size(16);
    ASSERT_EQ(reference.AddRequest(request), std::nullopt);
    msg::SampleBatch expected;
    ASSERT_TRUE(reference.ServeNext(&expected));
    const auto served = learner.Take(seconds(10));
    ASSERT_TRUE(served) << Log(run_dir / "replay-2.log");
    // Same rows and the same sampler position as the snapshot: the same batch.
    EXPECT_EQ(served->SerializeAsString(), expected.SerializeAsString());
    EXPECT_EQ(served->env_steps(), 51u);
    ASSERT_TRUE(actor.AwaitCredit([](const msg::Credit& c) { return c.max_actor_steps() == 52; },
                                  seconds(10)));

    // SIGTERM: a snapshot on the way out, and a clean exit.
    EXPECT_EQ(replay.Signal(SIGTERM), 0) << Log(run_dir / "replay-2.log");
  }
  const std::vector<fs::path> after = CompleteSnapshots(snapshots);
  ASSERT_EQ(after.size(), 2u);
  const ReplayCore final_state = LoadSnapshot(after[0], config);
  ExpectSameTable(reference.table(), final_state.table());
  EXPECT_EQ(final_state.limiter().inserted_total(), 51u);
  EXPECT_EQ(final_state.limiter().served(), 1u);
  EXPECT_EQ(final_state.counters().accepted_batches, 13u);
  fs::remove_all(run_dir);
}

}  // namespace
}  // namespace unthrottle::replay
