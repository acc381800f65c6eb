#include "learner/eval_channel.h"

#include <spdlog/spdlog.h>

#include "proto/wire/topics.h"

namespace unthrottle::learner {

EvalChannel::EvalChannel(wire::Participant& participant)
    : snapshots_(participant, wire::kEvalSnapshotsTopic),
      results_(participant, wire::kEvalResultsTopic) {}

bool EvalChannel::Send(LearnerCore& core, const std::function<bool()>& wait_for_reader) {
  if (!core.HasQueuedSnapshots()) return true;
  if (!reader_matched_) {
    if (!wait_for_reader()) return false;
    reader_matched_ = true;
  }
  for (const msg::EvalSnapshot* snapshot : core.TakeQueuedSnapshots(Clock::now())) {
    snapshots_.Publish(*snapshot);
    spdlog::info("learner: {}snapshot at env step {} (update {})",
                 snapshot->final() ? "final " : "", snapshot->env_step(), snapshot->update());
  }
  return true;
}

void EvalChannel::TakeResults(LearnerCore& core, std::chrono::milliseconds timeout) {
  if (!evaluator_seen_ && results_.MatchedWriters() > 0) evaluator_seen_ = true;
  for (auto result = results_.Take(timeout); result; result = results_.Poll())
    core.Acknowledge(result->message);
}

void EvalChannel::Republish(LearnerCore& core) {
  if (core.unacknowledged_snapshots() == 0 || snapshots_.MatchedReaders() < 1) return;
  for (const msg::EvalSnapshot* snapshot : core.TakeSnapshotsToResend(Clock::now())) {
    snapshots_.Publish(*snapshot);
    spdlog::info("learner: snapshot at env step {} (update {}) published again: not evaluated yet",
                 snapshot->env_step(), snapshot->update());
  }
}

void EvalChannel::AwaitCut(LearnerCore& core, std::chrono::milliseconds poll,
                           const std::function<void()>& each_round) {
  core.BeginCut(Clock::now());
  while (core.AwaitsCutAcknowledgments(Clock::now(), results_.MatchedWriters() > 0))
    Round(core, poll, each_round);
}

void EvalChannel::AwaitFinal(LearnerCore& core, std::chrono::milliseconds poll,
                             const std::function<void()>& each_round) {
  while (core.AwaitsFinalAcknowledgments(evaluator_seen_)) Round(core, poll, each_round);
}

void EvalChannel::Round(LearnerCore& core, std::chrono::milliseconds poll,
                        const std::function<void()>& each_round) {
  TakeResults(core, poll);
  Republish(core);
  each_round();
}

}  // namespace unthrottle::learner
