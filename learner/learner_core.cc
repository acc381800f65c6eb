#include "learner/learner_core.h"

#include <algorithm>
#include <stdexcept>
#include <string>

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
  // Every checkpoint is written after the snapshots of its index were queued.
  evaluated_through_ = env_steps;
  for (const msg::EvalSnapshot& snapshot : snapshots) QueueSnapshot(snapshot);
}

void LearnerCore::Start(Clock::time_point now) {
  last_batch_ = now;
  requests_.Progress(now);
}

msg::SampleRequest LearnerCore::Request(uint64_t index, bool repeat, Clock::time_point now) {
  msg::SampleRequest request;
  request.set_request_index(index);
  request.set_batch_size(batch_size_);
  request.set_repeat(repeat);
  requests_.AddSent(index, request, now);
  return request;
}

std::vector<msg::SampleRequest> LearnerCore::OpenWindow(Clock::time_point now) {
  std::vector<msg::SampleRequest> requests;
  while (next_request_ <= std::min(done_ + prefetch_, total_updates()))
    requests.push_back(Request(next_request_++, repeat_requests_, now));
  return requests;
}

bool LearnerCore::Receive(msg::SampleBatch batch, Clock::time_point now) {
  last_batch_ = now;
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

std::vector<msg::SampleRequest> LearnerCore::RequestsToResend(Clock::time_point now) {
  std::vector<msg::SampleRequest> again;
  for (const msg::SampleRequest* request : requests_.TakeDue(now)) {
    again.push_back(*request);
    again.back().set_repeat(true);
  }
  return again;
}

void LearnerCore::QueueSnapshot(msg::EvalSnapshot snapshot) {
  const SnapshotKey key{snapshot.env_step(), snapshot.final()};
  snapshots_.Add(key, std::move(snapshot));
}

std::vector<const msg::EvalSnapshot*> LearnerCore::TakeQueuedSnapshots(Clock::time_point now) {
  return snapshots_.TakeQueued(now);
}

std::vector<const msg::EvalSnapshot*> LearnerCore::TakeSnapshotsToResend(Clock::time_point now) {
  return snapshots_.TakeDue(now);
}

void LearnerCore::Acknowledge(const msg::EvalResult& result) {
  snapshots_.Acknowledge({result.env_step(), result.final()});
}

void LearnerCore::MarkSuspended(Clock::time_point now) {
  if (!suspend_since_) suspend_since_ = now;
}

bool LearnerCore::IdleLongEnoughToCut(Clock::time_point now, bool replay_reader_gone) const {
  if (!suspend_since_) return false;
  const auto idle = replay_reader_gone ? kCutIdle : kCutIdleMax;
  return now - std::max(*suspend_since_, last_batch_) >= idle;
}

}  // namespace unthrottle::learner
