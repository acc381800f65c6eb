// A TransitionBatch payload as the replay receives it: parsed like Subscriber<Msg> does, then
// admitted by ReplayCore (ValidateBatch, the per-actor sequence, the step budget) into a table
// that already holds rows. A refused batch changes no stored byte and is counted; an accepted
// one leaves only valid rows behind and advances the ring by its count.

#include "replay/batch_validation.h"
#include "replay/replay_core.h"
#include "tests/fuzz/fuzz_target.h"
#include "tests/fuzz/replay_fixture.h"

namespace unthrottle::fuzz {

Outcome FuzzTransitionBatch(const uint8_t* data, size_t size) {
  msg::TransitionBatch batch;
  if (size > INT32_MAX || !batch.ParseFromArray(data, static_cast<int>(size)))
    return Outcome::kRejected;

  replay::ReplayCore core(SmallReplayRun());
  // Actor 0 has sent steps 1..3 already: the table is not empty and the sequence has a past.
  FUZZ_CHECK(core.Admit(WellFormedBatch(0, 1, 3)).admission == replay::Admission::kInserted,
             "the fixture's batch is refused");
  const TableImage before = ImageOf(core.table());
  const replay::ReplayCounters counters = core.counters();
  const uint64_t inserted = core.limiter().inserted_total();

  const replay::AdmitResult result = core.Admit(batch);
  const replay::BatchSpec spec{kObsDim, kActDim, kNumActors, kEnvsPerActor};
  const bool valid = !replay::ValidateBatch(batch, spec).has_value();
  if (result.admission != replay::Admission::kInserted) {
    FUZZ_CHECK(!result.reason.empty(), "a refusal without a reason");
    FUZZ_CHECK(ImageOf(core.table()) == before, "a refused batch changed the table");
    FUZZ_CHECK(core.limiter().inserted_total() == inserted, "a refused batch was counted in");
    const bool counted = result.admission == replay::Admission::kRejected
                             ? core.counters().rejected_batches == counters.rejected_batches + 1
                             : core.counters().duplicate_batches == counters.duplicate_batches + 1;
    FUZZ_CHECK(counted, "a refused batch was not counted: " + result.reason);
    FUZZ_CHECK(result.admission != replay::Admission::kDuplicate || valid,
               "an invalid batch was called a duplicate");
    return Outcome::kRejected;
  }
  FUZZ_CHECK(valid, "ReplayCore admitted a batch ValidateBatch refuses");
  FUZZ_CHECK(core.limiter().inserted_total() == inserted + batch.count(),
             "inserted_total did not advance by count");
  FUZZ_CHECK(core.table().cursor().rows_inserted == before.cursor.rows_inserted + batch.count(),
             "the ring did not advance by count");
  CheckStoredRowsAreValid(core.table());
  return Outcome::kAccepted;
}

}  // namespace unthrottle::fuzz
