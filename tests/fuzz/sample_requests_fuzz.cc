// SampleRequest payloads as the replay receives them, interleaved with inserts of actors that
// follow their credit. The input is a list of records, each starting with a tag byte:
//   tag >= 0x80   actor (tag & 1) sends its next ((tag >> 1) & 7) + 1 steps, within its credit
//   tag <  0x80   the next `tag` bytes are a SampleRequest payload
// After every record the replay serves what it may. Every batch it serves answers the lowest
// pending request with the rows asked for, says env_steps = inserted_total, and is one the
// learner accepts (ViewSampleBatch, CheckBatch); credit never exceeds the allowance.

#include <map>

#include "learner/batch.h"
#include "replay/replay_core.h"
#include "tests/fuzz/fuzz_target.h"
#include "tests/fuzz/replay_fixture.h"

namespace unthrottle::fuzz {
namespace {

void CheckCredit(const replay::ReplayCore& core) {
  const replay::RateLimiter& limiter = core.limiter();
  uint64_t granted = 0;
  for (uint32_t actor = 0; actor < kNumActors; ++actor) {
    const msg::Credit credit = core.CreditFor(actor);
    FUZZ_CHECK(credit.max_actor_steps() >= credit.actor_inserted(),
               "credit below what the actor inserted");
    granted += credit.max_actor_steps();
  }
  FUZZ_CHECK(granted <= limiter.Allowance(), "credit beyond the allowance");
  FUZZ_CHECK(limiter.Allowance() <= static_cast<uint64_t>(kTotalSteps),
             "allowance beyond total_steps");
}

}  // namespace

Outcome FuzzSampleRequests(const uint8_t* data, size_t size) {
  replay::ReplayCore core(SmallReplayRun());
  uint64_t next_step[kNumActors] = {1, 1};
  std::map<uint64_t, uint32_t> queued;  // what the harness expects to be pending
  uint64_t last_served = 0;
  bool served_any = false;
  size_t at = 0;
  while (at < size) {
    const uint8_t tag = data[at++];
    if (tag >= 0x80) {
      const uint32_t actor = tag & 1;
      const uint64_t room = core.CreditFor(actor).max_actor_steps() - (next_step[actor] - 1);
      const uint32_t count = static_cast<uint32_t>(std::min<uint64_t>(((tag >> 1) & 7) + 1, room));
      if (count == 0) continue;
      const replay::AdmitResult result =
          core.Admit(WellFormedBatch(actor, next_step[actor], count));
      FUZZ_CHECK(result.admission == replay::Admission::kInserted,
                 "an actor within its credit was refused: " + result.reason);
      next_step[actor] += count;
    } else {
      const size_t length = std::min<size_t>(tag, size - at);
      msg::SampleRequest request;
      const bool parsed = request.ParseFromArray(data + at, static_cast<int>(length));
      at += length;
      if (!parsed) continue;
      const size_t pending = core.pending_requests();
      const std::optional<std::string> refused = core.AddRequest(request);
      FUZZ_CHECK(core.pending_requests() == pending + (refused ? 0 : 1),
                 "a request was queued and refused, or neither");
      if (!refused) {
        FUZZ_CHECK(request.request_index() > last_served, "an already served index was queued");
        FUZZ_CHECK(request.batch_size() >= 1 && request.batch_size() <= replay::kMaxSampleBatchSize,
                   "a request of batch_size " + std::to_string(request.batch_size()) + " queued");
        queued.emplace(request.request_index(), request.batch_size());
      }
    }
    msg::SampleBatch batch;
    while (core.ServeNext(&batch)) {
      served_any = true;
      FUZZ_CHECK(!queued.empty() && batch.request_index() == queued.begin()->first,
                 "served a request that is not the lowest pending one");
      FUZZ_CHECK(batch.batch_size() == queued.begin()->second, "served another batch_size");
      queued.erase(queued.begin());
      last_served = batch.request_index();
      FUZZ_CHECK(batch.env_steps() == core.limiter().inserted_total(),
                 "env_steps is not inserted_total");
      FUZZ_CHECK(core.limiter().inserted_total() >= core.limiter().StepsToServe(last_served),
                 "request served before the rate limiter allowed it");
      try {
        const learner::BatchView view = learner::ViewSampleBatch(
            batch, static_cast<int>(kObsDim), static_cast<int>(kActDim), /*batch_size=*/0);
        learner::CheckBatch(view, static_cast<int>(kObsDim), static_cast<int>(kActDim));
      } catch (const learner::BatchError& error) {
        Fail(std::string("the learner rejects a batch the replay served: ") + error.what());
      }
    }
    CheckCredit(core);
  }
  return served_any ? Outcome::kAccepted : Outcome::kRejected;
}

}  // namespace unthrottle::fuzz
