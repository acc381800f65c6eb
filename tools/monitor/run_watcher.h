#pragma once
// One run as the monitor sees it: a participant in the run's domain (the run id gives the
// discovery tag and the partition) with observer readers on the topics that describe the run,
// feeding a RunState.
//
// It only reads, and only as an observer (wire::ReaderKind::kObserver: best-effort, keep-last),
// so it never slows a writer down; when it falls behind it drops messages and counts them
// (RunSnapshot.integrity.monitor_dropped). It reads `stats`, `episodes`, `eval_results` and
// `control`, never the topics whose writers wait for their readers before the first publish
// (credit, transitions, sample_requests, sample_batches, eval_snapshots), where it could stand
// in for a role's missing reader. `eval_results` is one whose writer waits, for the launcher;
// the launcher creates its reader before it starts any role, so the monitor is never the
// first one there in a launched run.

#include <google/protobuf/message.h>

#include <functional>
#include <memory>
#include <string>

#include "proto/wire/pubsub.h"
#include "tools/monitor/run_state.h"

namespace unthrottle::monitor {

// Every message taken, before it goes into the state (the --json stream).
using MessageSink =
    std::function<void(const std::string& topic, const std::string& sender, uint64_t sequence,
                       const google::protobuf::Message& message)>;

class RunWatcher {
 public:
  // Joins the run as sender "monitor" (options.sender is overwritten). Throws WireError.
  RunWatcher(wire::ParticipantOptions options, double lost_after_s, Clock::time_point started);

  // Takes every message that has arrived, in topic order, into the state (and `sink`, when
  // set), then updates liveness. Never blocks.
  void Poll(Clock::time_point now, const MessageSink& sink);

  RunState& state() { return state_; }
  const RunState& state() const { return state_; }
  // Writers of `stats` currently matched: DDS's own count of the run's live roles.
  int MatchedStatsWriters() const { return stats_.MatchedWriters(); }

 private:
  static wire::ParticipantOptions AsMonitor(wire::ParticipantOptions options);

  wire::Participant participant_;
  wire::Subscriber<msg::Stats> stats_;
  wire::Subscriber<msg::EpisodeSummary> episodes_;
  wire::Subscriber<msg::EvalResult> results_;
  wire::Subscriber<msg::Control> control_;
  RunState state_;
};

}  // namespace unthrottle::monitor
