#pragma once
// What a finished run left for the lockstep comparisons: its outcome, curve.csv as written,
// and the learner's last checkpoint.

#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>

#include "deploy/launcher.h"
#include "learner/checkpoint_file.h"
#include "tests/deploy/run_test_util.h"
#include "unthrottle/checkpoint.pb.h"

namespace unthrottle::deploy::testing {

struct Finished {
  RunOutcome outcome;
  std::string curve_csv;
  ckpt::Checkpoint checkpoint;  // the newest: the learner's last
};

// Throws std::runtime_error when the run folder holds no checkpoint.
inline Finished CollectFinished(RunOutcome outcome, const std::filesystem::path& dir) {
  const std::optional<std::filesystem::path> newest = learner::NewestCheckpoint(dir);
  if (!newest) throw std::runtime_error("no checkpoint in " + dir.string());
  return Finished{std::move(outcome), ReadFile(dir / "curve.csv"),
                  learner::ReadCheckpointFile(*newest)};
}

}  // namespace unthrottle::deploy::testing
