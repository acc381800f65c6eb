#include "learner/learner_stats.h"

#include "common/role_name.h"
#include "common/seconds.h"
#include "proto/unthrottle/stats_keys.h"

namespace unthrottle::learner {

msg::Stats LearnerStats::Take(Clock::time_point now, Trainer& trainer, const LearnerCore& core,
                              const CheckpointWriter& checkpoints,
                              const wire::ReceiveStats& batches) {
  const double interval = Seconds(now - last_);
  msg::Stats stats;
  stats.set_role(RoleName::Learner().str());
  stats.set_wall_time_s(Seconds(now - started_));
  trainer.AddStats(core, checkpoints, weights_version_, interval, stats);
  auto& values = *stats.mutable_values();
  values[stats::kWaitFrac] = interval > 0 ? Seconds(waiting_) / interval : 0;
  values[stats::kBatchGaps] = static_cast<double>(batches.gaps);
  values[stats::kBatchMalformed] = static_cast<double>(batches.malformed);
  last_ = now;
  waiting_ = Clock::duration::zero();
  return stats;
}

}  // namespace unthrottle::learner
