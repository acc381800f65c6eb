#pragma once
// The environment steps a run's actors have taken, as the launcher and the TensorBoard
// recorder read them off the run's topics: per actor the largest count it has reported, from
// its stats (stats::kActorSteps, about once a second, mid-episode too) or from its episode
// summaries (EpisodeSummary.total_steps, at each episode's end), summed over actors. The
// largest, so that the sum never goes back when a message arrives late or a restarted actor
// reports from where the replay's credit lets it continue.
//
// Cost: O(log actors) per message, O(actors) for total(). Not thread-safe.

#include <cstdint>
#include <map>
#include <string>

#include "unthrottle/messages.pb.h"

namespace unthrottle {

class ActorStepTally {
 public:
  // Stats of `sender` count when it names an actor ("actor/<id>", RoleName) and they carry
  // stats::kActorSteps; anything else is ignored.
  void Note(const std::string& sender, const msg::Stats& stats);
  void Note(const msg::EpisodeSummary& episode);

  // Over all actors seen, the largest step count each reported.
  uint64_t total() const;

 private:
  void NoteSteps(const std::string& actor, uint64_t steps);

  std::map<std::string, uint64_t> largest_;  // "actor/<id>" -> its largest count
};

}  // namespace unthrottle
