#pragma once
// The learner role's Stats{role "learner"} on `stats`, about once a second
// (learner_service.h): the trainer's (Trainer::AddStats: the core's counters, updates per
// second, the newest weights version, checkpoints, log_alpha, the mean diagnostics) and what
// the loop around them measures: the wall time since the role started, the share of the
// interval it spent waiting for sample batches (wait_frac) and the sample batches' receive
// counters (batch_gaps, batch_malformed). Without the wire: the caller hands in its
// subscriber's counters and publishes what Take returns.
//
// Cost: Take O(size of the stats). Not thread-safe.

#include <chrono>
#include <cstdint>

#include "learner/checkpoint_file.h"
#include "learner/learner_core.h"
#include "learner/train_step.h"
#include "proto/wire/raw_endpoint.h"
#include "unthrottle/messages.pb.h"

namespace unthrottle::learner {

class LearnerStats {
 public:
  using Clock = std::chrono::steady_clock;
  static constexpr std::chrono::seconds kInterval{1};

  // The role started at `now`: the wall time and the first interval count from it.
  void Start(Clock::time_point now) { started_ = last_ = now; }
  // Whether kInterval has passed at `now` since the previous Take (or the start).
  bool Due(Clock::time_point now) const { return now - last_ >= kInterval; }
  // `waited` of this interval went waiting for a sample batch.
  void AddWaiting(Clock::duration waited) { waiting_ += waited; }
  // Weights of `version` were published: the newest goes on the stats as weights_version.
  void WeightsPublished(uint64_t version) { weights_version_ = version; }

  // The stats at `now` over the interval since the previous Take (or the start), with
  // `batches` the receive counters of the sample batches' subscriber; the next interval
  // starts at `now`. wait_frac is 0 over an empty interval.
  msg::Stats Take(Clock::time_point now, Trainer& trainer, const LearnerCore& core,
                  const CheckpointWriter& checkpoints, const wire::ReceiveStats& batches);

 private:
  Clock::time_point started_{};
  Clock::time_point last_{};
  Clock::duration waiting_{0};
  uint64_t weights_version_ = 0;
};

}  // namespace unthrottle::learner
