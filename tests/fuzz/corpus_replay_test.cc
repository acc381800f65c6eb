// Every fuzz target over its committed corpus (tests/fuzz/corpus/<target>/) and a bounded
// number of deterministic mutations of it, in every build: what libFuzzer does for hours in a
// clang build, here for a few seconds per target so that CI runs the targets' checks too.
// A failed check names the target and the input and saves the input next to the test
// (<build>/tests/fuzz/failures/<target>-<n>.bin) for the libFuzzer build to reproduce:
//   build-fuzz-clang/bin/fuzz_<target> <that file>
// UNTHROTTLE_FUZZ_MUTATIONS overrides the number of mutations per target.

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "tests/fuzz/fuzz_target.h"
#include "tests/fuzz/mutator.h"

namespace unthrottle::fuzz {
namespace {

namespace fs = std::filesystem;

constexpr int kDefaultMutations = 3000;

struct Violation : std::runtime_error {
  using std::runtime_error::runtime_error;
};

std::string ReadFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream bytes;
  bytes << in.rdbuf();
  return bytes.str();
}

int Mutations() {
  const char* value = std::getenv("UNTHROTTLE_FUZZ_MUTATIONS");
  return value != nullptr && *value != '\0' ? std::atoi(value) : kDefaultMutations;
}

// 64-bit FNV-1a of the target's name: each target gets its own mutation stream.
uint64_t SeedOf(const std::string& name) {
  uint64_t hash = 14695981039346656037ull;
  for (char c : name) hash = (hash ^ static_cast<uint8_t>(c)) * 1099511628211ull;
  return hash;
}

class CorpusReplay : public ::testing::TestWithParam<std::string> {
 protected:
  static void SetUpTestSuite() {
    QuietLibraries();
    SetFailureHandler([](const std::string& what) { throw Violation(what); });
  }
  static void TearDownTestSuite() { SetFailureHandler(nullptr); }

  // Runs one input; false (with the failure reported and the input saved) on a violation.
  bool RunOne(const Target& target, const std::string& input, const std::string& origin,
              Outcome* outcome) {
    try {
      *outcome = target.entry(reinterpret_cast<const uint8_t*>(input.data()), input.size());
      return true;
    } catch (const Violation& violation) {
      const fs::path saved =
          fs::path(FUZZ_FAILURES_DIR) / (std::string(target.name) + "-" + origin + ".bin");
      fs::create_directories(saved.parent_path());
      std::ofstream(saved, std::ios::binary) << input;
      ADD_FAILURE() << target.name << ", " << origin << " (" << input.size() << " bytes, saved as "
                    << saved.string() << "): " << violation.what();
      return false;
    }
  }
};

TEST_P(CorpusReplay, SeedsAndMutationsKeepEveryPromise) {
  const Target* target = FindTarget(GetParam());
  ASSERT_NE(target, nullptr);
  const fs::path folder = fs::path(FUZZ_CORPUS_DIR) / target->name;
  ASSERT_TRUE(fs::is_directory(folder)) << folder << " is missing";
  std::vector<fs::path> files;
  for (const fs::directory_entry& entry : fs::directory_iterator(folder))
    if (entry.is_regular_file()) files.push_back(entry.path());
  std::sort(files.begin(), files.end());
  ASSERT_FALSE(files.empty()) << folder << " holds no seeds";

  std::vector<std::string> corpus;
  int accepted = 0;
  for (const fs::path& file : files) {
    corpus.push_back(ReadFile(file));
    Outcome outcome;
    if (!RunOne(*target, corpus.back(), file.filename().string(), &outcome)) return;
    if (outcome == Outcome::kAccepted) ++accepted;
  }
  // Seeds that no longer reach the accepting path (after a format change) fuzz nothing deep.
  EXPECT_GT(accepted, 0) << "no seed in " << folder << " is accepted any more";

  Mutator mutator(SeedOf(target->name));
  std::string last;
  int mutated_accepted = 0;
  const int mutations = Mutations();
  for (int i = 0; i < mutations; ++i) {
    // Half the time a fresh seed, half the time the last input again: deeper changes.
    const std::string& base = (i % 2 == 0 || last.empty()) ? corpus[i / 2 % corpus.size()] : last;
    last = mutator.Mutate(base, corpus);
    Outcome outcome;
    if (!RunOne(*target, last, "mutation-" + std::to_string(i), &outcome)) return;
    if (outcome == Outcome::kAccepted) ++mutated_accepted;
  }
  std::printf("%s: %zu seeds (%d accepted), %d mutations (%d accepted)\n", target->name,
              corpus.size(), accepted, mutations, mutated_accepted);
}

std::vector<std::string> TargetNames() {
  std::vector<std::string> names;
  for (const Target& target : Targets()) names.push_back(target.name);
  return names;
}

INSTANTIATE_TEST_SUITE_P(Targets, CorpusReplay, ::testing::ValuesIn(TargetNames()),
                         [](const ::testing::TestParamInfo<std::string>& info) {
                           return info.param;
                         });

}  // namespace
}  // namespace unthrottle::fuzz
