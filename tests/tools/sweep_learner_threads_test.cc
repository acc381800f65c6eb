// How a study's runs share the machine's cores, as run_info.txt records it: `unthrottle study`
// running J runs at a time (--jobs J, at most the number of runs) gives each learner
// floor(cores / J) threads, at least 1; --set sac.num_threads=N gives each N, whatever J.
// Cores are this machine's (MachineCores, as the launcher counts them), so the expectations
// hold on any machine.

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <string>

#include "common/run_config.h"
#include "unthrottle_cli.h"

namespace {

using unthrottle::MachineCores;
using unthrottle::study::RunUnthrottle;
using unthrottle::study::Slurp;

// The smallest toy study there is (one seed: baseline and gated, 2 runs) on the budget of
// study_command_test, `--jobs` and `--set` appended; returns the study folder, removed by the
// caller.
std::filesystem::path RunTinyStudy(const std::string& name, const std::string& options) {
  const auto out = std::filesystem::temp_directory_path() /
                   ("sweep-threads-" + name + "-" + std::to_string(getpid()));
  std::filesystem::remove_all(out);
  const std::string args =
      "study toy --seeds 1 --studies gated --steps 2500 --eval-every 1000 --set "
      "replay.learning_starts=500 " +
      options + " --out " + out.string();
  const int status = RunUnthrottle(args, out.string() + ".log");
  EXPECT_EQ(status, 0) << Slurp(out.string() + ".log");
  std::filesystem::remove(out.string() + ".log");
  return out;
}

// The learner_threads line of each run's run_info.txt, one per run.
void ExpectLearnerThreads(const std::filesystem::path& study, const std::string& expected) {
  for (const char* run : {"baseline-s1", "gated-s1"}) {
    const std::string info = Slurp(study / "runs" / run / "run_info.txt");
    const std::string line = "learner_threads: " + expected + "\n";
    EXPECT_NE(info.find(line), std::string::npos) << run << " lacks \"" << line << "\"\n" << info;
    EXPECT_EQ(info.find("learner_threads: "), info.rfind("learner_threads: ")) << info;
  }
}

std::string Auto(int threads, int cores, int runs) {
  return std::to_string(threads) + " (auto: " + std::to_string(cores) + " cores, " +
         std::to_string(runs) + (runs == 1 ? " run" : " runs") + " at a time)";
}

TEST(SweepLearnerThreads, OneRunAtATimeGivesEachLearnerEveryCore) {
  const int cores = MachineCores();
  const auto study = RunTinyStudy("jobs1", "--jobs 1");
  ExpectLearnerThreads(study, Auto(cores, cores, /*runs=*/1));
  std::filesystem::remove_all(study);
}

TEST(SweepLearnerThreads, TwoRunsAtATimeGiveEachLearnerHalfTheCores) {
  const int cores = MachineCores();
  const auto study = RunTinyStudy("jobs2", "--jobs 2");
  ExpectLearnerThreads(study, Auto(std::max(1, cores / 2), cores, /*runs=*/2));
  std::filesystem::remove_all(study);
}

TEST(SweepLearnerThreads, SacNumThreadsOverridesTheShareOfTheCores) {
  const auto study = RunTinyStudy("set", "--jobs 2 --set sac.num_threads=3");
  ExpectLearnerThreads(study, "3 (sac.num_threads)");
  std::filesystem::remove_all(study);
}

}  // namespace
