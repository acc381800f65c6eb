#pragma once
// A run's TensorBoard scalars, <run_dir>/tb/events.out.tfevents.*, recorded by the launcher
// from the messages it receives on the run's `stats`, `episodes` and `eval_results` topics
// (so in embedded and process mode alike, the roles unchanged). docs/tensorboard.md is the
// user's page.
//
// Tags, all against environment steps:
//   <sender>/<key>          every value of every Stats message, as stats.jsonl has it: the
//                           learner's losses, alpha and per-dimension diagnostics
//                           ("learner/sat_frac/0"), the replay's counters, each actor's
//                           ("actor/0/steps_per_s"), the evaluator's
//   replay/inserted_per_s   transitions inserted, sample requests served and environment
//   replay/served_per_s     steps collected per second, between two consecutive replay stats
//   replay/collected_per_s
//   episode/train_return    each training episode's return, environment score and length
//   episode/score
//   episode/length
//   eval/<metric>           every metric of every evaluation ("eval/return")
// Steps: a learner's stats at their env_steps (Credit.collected_total when its last batch
// was served); the replay's at their collected_total; an evaluation at its env_step; actors',
// the evaluator's and episodes at the steps the actors have reported so far, summed over
// actors (each actor's largest actor_steps or episode total_steps seen).

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "common/actor_step_tally.h"
#include "deploy/tensorboard/event_writer.h"
#include "unthrottle/config.pb.h"
#include "unthrottle/messages.pb.h"

namespace unthrottle::tb {

struct ScalarEvent {
  int64_t step = 0;
  std::vector<Scalar> scalars;  // sorted by tag, but for the replay's rates (last)
};

// The tags and steps above, from messages in the order they are received. O(values) each.
class ScalarMapper {
 public:
  ScalarEvent Map(const std::string& sender, const msg::Stats& stats);
  ScalarEvent Map(const msg::EpisodeSummary& episode);
  ScalarEvent Map(const msg::EvalResult& result);

 private:
  struct ReplayReading {
    double wall_time_s = 0;
    double inserted = 0, served = 0, collected = 0;
  };
  ActorStepTally actor_steps_;
  std::optional<ReplayReading> last_replay_;
};

// Records into <run_dir>/tb/ (event_writer.h: a resumed run continues the file) when the
// run's config has log.tensorboard (the default); does nothing otherwise.
class RunRecorder {
 public:
  // Throws std::runtime_error naming the folder or file when it cannot open one.
  RunRecorder(const config::RunConfig& config, const std::filesystem::path& run_dir);
  // Flushes what is left.
  ~RunRecorder();
  RunRecorder(const RunRecorder&) = delete;
  RunRecorder& operator=(const RunRecorder&) = delete;

  void Record(const std::string& sender, const msg::Stats& stats);
  void Record(const msg::EpisodeSummary& episode);
  void Record(const msg::EvalResult& result);
  // Writes what was recorded since the last Flush; call after each batch of messages. A
  // failed write is logged once and ends the recording; the run goes on without it.
  void Flush();

 private:
  void Write(const ScalarEvent& event);

  std::optional<EventWriter> writer_;
  ScalarMapper mapper_;
};

}  // namespace unthrottle::tb
