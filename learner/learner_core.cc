#include "learner/learner_core.h"

#include <spdlog/fmt/fmt.h>

#include <algorithm>
#include <stdexcept>
#include <string>

#include "common/seconds.h"
#include "proto/unthrottle/stats_keys.h"

namespace unthrottle::learner {

LearnerCore::LearnerCore(const config::RunConfig& config, bool repeat_requests)
    : protocol_(config),
      batch_size_(static_cast<uint32_t>(config.sac().batch_size())),
      prefetch_(static_cast<uint64_t>(config.sac().prefetch())),
      weights_every_(static_cast<uint64_t>(config.sac().weights_every())),
      checkpoint_every_(
          static_cast<uint64_t>(std::max<int64_t>(0, config.sac().checkpoint_every()))),
      repeat_requests_(repeat_requests),
      requests_(decltype(requests_)::Resend::kAllAfterSilence, kRequestResend),
      snapshots_(decltype(snapshots_)::Resend::kEach, kEvalResend) {}

void LearnerCore::Restore(uint64_t done, uint64_t env_steps,
                          const std::vector<msg::EvalSnapshot>& snapshots) {
  if (done > total_updates())
    throw std::invalid_argument("learner: the checkpoint has " + std::to_string(done) +
                                " indices done, this run has only " +
                                std::to_string(total_updates()));
  done_ = done;
  next_request_ = done + 1;
  env_steps_ = env_steps;
  trained_ = done;
  // Every checkpoint is written after the snapshots of its index were queued.
  evaluated_through_ = env_steps;
  for (const msg::EvalSnapshot& snapshot : snapshots) QueueSnapshot(snapshot);
}

void LearnerCore::Start(Clock::time_point now) {
  last_batch_ = replay_heard_ = now;
  requests_.Progress(now);
}

msg::SampleRequest LearnerCore::Request(uint64_t index, bool repeat, Clock::time_point now) {
  msg::SampleRequest request;
  request.set_request_index(index);
  request.set_batch_size(batch_size_);
  request.set_repeat(repeat);
  requests_.AddSent(index, request, now);
  ++requests_sent_;
  return request;
}

std::vector<msg::SampleRequest> LearnerCore::OpenWindow(Clock::time_point now) {
  std::vector<msg::SampleRequest> requests;
  while (next_request_ <= std::min(done_ + prefetch_, total_updates()))
    requests.push_back(Request(next_request_++, repeat_requests_, now));
  return requests;
}

bool LearnerCore::Receive(msg::SampleBatch batch, Clock::time_point now) {
  last_batch_ = replay_heard_ = now;
  requests_.Progress(now);
  const uint64_t index = batch.request_index();
  if (index <= done_ || index >= next_request_ || pending_.count(index) > 0) {
    ++unexpected_;
    return false;
  }
  requests_.Acknowledge(index);
  pending_.emplace(index, std::move(batch));
  return true;
}

std::optional<msg::SampleBatch> LearnerCore::TakeNext() {
  const auto next = pending_.find(done_ + 1);
  if (next == pending_.end()) return std::nullopt;
  msg::SampleBatch batch = std::move(next->second);
  pending_.erase(next);
  ++done_;
  return batch;
}

std::vector<uint64_t> LearnerCore::InitialEvaluations() {
  std::vector<uint64_t> steps;
  if (protocol_.eval_at_start()) steps.push_back(0);
  const uint64_t warm_up = static_cast<uint64_t>(std::max<int64_t>(0, protocol_.learning_starts()));
  for (uint64_t step : protocol_.EvaluationsDue(evaluated_through_, warm_up)) steps.push_back(step);
  evaluated_through_ = std::max(evaluated_through_, warm_up);
  return steps;
}

void LearnerCore::CountTrained() {
  ++trained_;
  consecutive_rejections_ = 0;
}

void LearnerCore::CountRejected() {
  ++rejected_;
  ++consecutive_rejections_;
}

LearnerCore::AfterIndex LearnerCore::FinishIndex(uint64_t batch_env_steps, Clock::time_point now) {
  AfterIndex after;
  env_steps_ = std::max(env_steps_, batch_env_steps);
  if (next_request_ <= total_updates())
    after.request = Request(next_request_++, repeat_requests_, now);
  after.evaluations = protocol_.EvaluationsDue(evaluated_through_, env_steps_);
  evaluated_through_ = env_steps_;
  after.checkpoint = checkpoint_every_ > 0 && done_ % checkpoint_every_ == 0;
  after.weights = WeightsDue();
  return after;
}

bool LearnerCore::WeightsDue() const {
  return done_ % weights_every_ == 0 || done_ == total_updates();
}

std::vector<msg::SampleRequest> LearnerCore::RequestsToResend(Clock::time_point now,
                                                              int replay_readers) {
  const bool new_reader = replay_readers_ && replay_readers > *replay_readers_;
  replay_readers_ = replay_readers;
  std::vector<msg::SampleRequest> again;
  for (const msg::SampleRequest* request :
       new_reader ? requests_.TakeAllSent(now) : requests_.TakeDue(now)) {
    again.push_back(*request);
    again.back().set_repeat(true);
  }
  requests_sent_ += again.size();
  requests_resent_ += again.size();
  return again;
}

std::optional<std::string> LearnerCore::ReplayLost(Clock::time_point now,
                                                   Clock::duration lost_after) const {
  if (finished() || now - replay_heard_ < lost_after) return std::nullopt;
  return fmt::format(
      "learner: the replay was silent for {:.0f} s (no sample batch, no stats) with {} of {} "
      "updates done: taken for lost (its process or the network to its host is gone); the run "
      "stops",
      Seconds(now - replay_heard_), done_, total_updates());
}

void LearnerCore::QueueSnapshot(msg::EvalSnapshot snapshot) {
  const SnapshotKey key{snapshot.env_step(), snapshot.final()};
  snapshots_.Add(key, std::move(snapshot));
}

std::vector<const msg::EvalSnapshot*> LearnerCore::TakeQueuedSnapshots(Clock::time_point now) {
  return snapshots_.TakeQueued(now);
}

std::vector<const msg::EvalSnapshot*> LearnerCore::TakeSnapshotsToResend(Clock::time_point now) {
  std::vector<const msg::EvalSnapshot*> again = snapshots_.TakeDue(now);
  snapshots_republished_ += again.size();
  return again;
}

void LearnerCore::Acknowledge(const msg::EvalResult& result) {
  snapshots_.Acknowledge({result.env_step(), result.final()});
}

void LearnerCore::Suspend(Clock::time_point now, bool by_host) {
  if (!suspend_since_) suspend_since_ = now;
  host_stopped_ = host_stopped_ || by_host;
}

bool LearnerCore::IdleLongEnoughToCut(Clock::time_point now, bool replay_reader_gone) const {
  if (!suspend_since_) return false;
  const auto idle = replay_reader_gone ? kCutIdle : kCutIdleMax;
  return now - std::max(*suspend_since_, last_batch_) >= idle;
}

bool LearnerCore::AwaitsCutAcknowledgments(Clock::time_point now, bool evaluator_matched) const {
  return unacknowledged_snapshots() > 0 && evaluator_matched && cut_since_ &&
         now - *cut_since_ < kCutAckWait;
}

bool LearnerCore::AwaitsFinalAcknowledgments(bool evaluator_seen) const {
  return unacknowledged_snapshots() > 0 && evaluator_seen && !stopped_ && !host_stopped_;
}

void LearnerCore::AddStats(msg::Stats& stats) const {
  auto& values = *stats.mutable_values();
  values[stats::kUpdates] = static_cast<double>(done_);
  values["applied_updates"] = static_cast<double>(trained_);
  values[stats::kTotalUpdates] = static_cast<double>(total_updates());
  values[stats::kEnvSteps] = static_cast<double>(env_steps_);
  values["requests_sent"] = static_cast<double>(requests_sent_);
  values["requests_resent"] = static_cast<double>(requests_resent_);
  values["pending_batches"] = static_cast<double>(pending_.size());
  values[stats::kRejectedBatches] = static_cast<double>(rejected_);
  values[stats::kUnexpectedBatches] = static_cast<double>(unexpected_);
  values["unacknowledged_snapshots"] = static_cast<double>(snapshots_.size());
  values["snapshots_republished"] = static_cast<double>(snapshots_republished_);
}

}  // namespace unthrottle::learner
