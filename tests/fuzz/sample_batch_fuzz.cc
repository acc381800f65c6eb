// A SampleBatch payload as the learner receives it: parsed like Subscriber<Msg> does, viewed
// in place (ViewSampleBatch) and checked (CheckBatch) for the learner's spaces, as
// LearnerService::Apply does before an update. A batch is refused only with BatchError; one
// that passes has every array as long as the view says and every value finite.

#include <cmath>

#include "learner/batch.h"
#include "tests/fuzz/fuzz_target.h"

namespace unthrottle::fuzz {
namespace {

constexpr int kObsDim = 2;
constexpr int kActDim = 1;
constexpr int kBatchSize = 4;  // the learner's sac.batch_size in this harness

void CheckFinite(const char* field, const float* values, long long count) {
  for (long long i = 0; i < count; ++i)
    FUZZ_CHECK(std::isfinite(values[i]), std::string("CheckBatch let a non-finite ") + field +
                                             " through at " + std::to_string(i));
}

}  // namespace

Outcome FuzzSampleBatch(const uint8_t* data, size_t size) {
  msg::SampleBatch batch;
  if (size > INT32_MAX || !batch.ParseFromArray(data, static_cast<int>(size)))
    return Outcome::kRejected;
  // Any size (the replay's answer to a request of any size), then the learner's own.
  Outcome outcome = Outcome::kRejected;
  for (int batch_size : {0, kBatchSize}) {
    learner::BatchView view;
    try {
      view = learner::ViewSampleBatch(batch, kObsDim, kActDim, batch_size);
      learner::CheckBatch(view, kObsDim, kActDim);
    } catch (const learner::BatchError&) {
      continue;
    }
    const long long rows = view.size;
    FUZZ_CHECK(rows > 0 && rows == static_cast<long long>(batch.batch_size()), "view size");
    FUZZ_CHECK(batch_size == 0 || rows == batch_size, "a batch of another size passed");
    FUZZ_CHECK(batch.obs_size() == rows * kObsDim && batch.next_obs_size() == rows * kObsDim &&
                   batch.action_size() == rows * kActDim && batch.blame_size() == rows * kActDim &&
                   batch.reward_size() == rows && batch.terminated_size() == rows,
               "an array of the wrong length passed");
    CheckFinite("obs", view.obs, rows * kObsDim);
    CheckFinite("action", view.action, rows * kActDim);
    CheckFinite("reward", view.reward, rows);
    CheckFinite("next_obs", view.next_obs, rows * kObsDim);
    CheckFinite("terminated", view.terminated, rows);
    CheckFinite("blame", view.blame, rows * kActDim);
    outcome = Outcome::kAccepted;
  }
  return outcome;
}

}  // namespace unthrottle::fuzz
