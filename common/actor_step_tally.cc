#include "common/actor_step_tally.h"

#include <algorithm>

#include "common/role_name.h"
#include "proto/unthrottle/stats_keys.h"

namespace unthrottle {

void ActorStepTally::Note(const std::string& sender, const msg::Stats& stats) {
  if (!IsActorName(sender)) return;
  const auto steps = stats.values().find(stats::kActorSteps);
  if (steps == stats.values().end() || !(steps->second >= 0)) return;
  NoteSteps(sender, static_cast<uint64_t>(steps->second));
}

void ActorStepTally::Note(const msg::EpisodeSummary& episode) {
  NoteSteps(RoleName::Actor(episode.actor_id()).str(), episode.total_steps());
}

uint64_t ActorStepTally::total() const {
  uint64_t sum = 0;
  for (const auto& [actor, steps] : largest_) sum += steps;
  return sum;
}

void ActorStepTally::NoteSteps(const std::string& actor, uint64_t steps) {
  uint64_t& largest = largest_[actor];
  largest = std::max(largest, steps);
}

}  // namespace unthrottle
