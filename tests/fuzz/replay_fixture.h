#pragma once
// What the replay-side fuzz targets share: a small run (the toy's spaces, two actors of two
// environments, an 8-row ring so that inserts wrap), well-formed batches for it, and a copy
// of a table's whole state to prove that a refused input changed nothing.

#include <cstdint>
#include <string>
#include <vector>

#include "replay/table.h"
#include "unthrottle/config.pb.h"
#include "unthrottle/messages.pb.h"

namespace unthrottle::fuzz {

inline constexpr uint32_t kObsDim = 2;
inline constexpr uint32_t kActDim = 1;
inline constexpr uint32_t kNumActors = 2;
inline constexpr uint32_t kEnvsPerActor = 2;
inline constexpr int64_t kCapacity = 8;
inline constexpr int64_t kTotalSteps = 1000;

// A resolved config for ReplayCore: the spaces above, learning_starts 2, lead 4.
config::RunConfig SmallReplayRun();

// Steps first_step .. first_step + count - 1 of `actor`, every value finite and distinct.
msg::TransitionBatch WellFormedBatch(uint32_t actor, uint64_t first_step, uint32_t count);

// Every column's bytes (all capacity slots) and the cursor.
struct TableImage {
  std::vector<std::string> columns;
  replay::TableCursor cursor;
  bool operator==(const TableImage& other) const {
    return columns == other.columns && cursor.size == other.cursor.size &&
           cursor.next == other.cursor.next && cursor.rows_inserted == other.cursor.rows_inserted;
  }
};
TableImage ImageOf(const replay::Table& table);

// Fails the target unless every stored row is one ValidateBatch could have let in: finite
// floats, blame 0 or 1, terminated/truncated 0 or 1, actor and env ids within the run.
void CheckStoredRowsAreValid(const replay::Table& table);

}  // namespace unthrottle::fuzz
