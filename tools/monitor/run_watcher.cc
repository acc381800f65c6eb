#include "tools/monitor/run_watcher.h"

#include "proto/wire/topics.h"

namespace unthrottle::monitor {
namespace {

// Drains `subscriber`, handing each message to `sink` and then `apply`.
template <class Msg, class Apply>
void Drain(wire::Subscriber<Msg>& subscriber, const MessageSink& sink, Apply apply) {
  wire::Received<Msg> received;
  while (subscriber.TakeInto(received, std::chrono::nanoseconds(0))) {
    if (sink) sink(subscriber.topic().name, received.sender, received.sequence, received.message);
    apply(received);
  }
}

}  // namespace

wire::ParticipantOptions RunWatcher::AsMonitor(wire::ParticipantOptions options) {
  options.sender = "monitor";
  return options;
}

RunWatcher::RunWatcher(wire::ParticipantOptions options, double lost_after_s,
                       Clock::time_point started)
    : participant_(AsMonitor(std::move(options))),
      stats_(participant_, wire::kStatsTopic, wire::ReaderKind::kObserver),
      episodes_(participant_, wire::kEpisodesTopic, wire::ReaderKind::kObserver),
      results_(participant_, wire::kEvalResultsTopic, wire::ReaderKind::kObserver),
      control_(participant_, wire::kControlTopic, wire::ReaderKind::kObserver),
      state_(participant_.run_id(), lost_after_s, started) {}

void RunWatcher::Poll(Clock::time_point now, const MessageSink& sink) {
  Drain(stats_, sink, [&](const wire::Received<msg::Stats>& received) {
    state_.OnStats(received.sender, received.sequence, received.message, now);
  });
  Drain(episodes_, sink, [&](const wire::Received<msg::EpisodeSummary>& received) {
    state_.OnEpisode(received.message, now);
  });
  Drain(results_, sink, [&](const wire::Received<msg::EvalResult>& received) {
    state_.OnEvalResult(received.message, now);
  });
  Drain(control_, sink, [&](const wire::Received<msg::Control>& received) {
    state_.OnControl(received.message, now);
  });
  state_.SetMonitorDropped(stats_.stats().gaps + episodes_.stats().gaps + results_.stats().gaps +
                           control_.stats().gaps);
  state_.SetMatchedStatsWriters(stats_.MatchedWriters());
  state_.CheckLiveness(now);
}

}  // namespace unthrottle::monitor
