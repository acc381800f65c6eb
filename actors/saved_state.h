#pragma once
// What an actor's saved state (actor_state_file.h) means, without the wire: whether a state
// fits this run's actor, what it continues from when the replay holds `have` of its
// transitions, and the state of an actor as it stands (what a cut or a stop saves). The actor
// service reads and writes the file and applies the answers (actor_service.h "Resume and
// faults").
//
// What is sent and what is saved never overlap: `sent` counts the transitions that went out
// (those the replay had not acknowledged are kept as batches, and PlanResume sends again what
// the replay lacks of them), while the blame windows' held transitions were never sent and are
// saved with the collector (Collector::State), so a resumed actor sends them once, when the
// uninterrupted one would have: steps = sent + held.
//
// Cost: O(size of the unacknowledged batches). Not thread-safe (no shared state).

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "actors/actor_core.h"
#include "actors/actor_state.pb.h"
#include "actors/collector.h"
#include "actors/env.h"
#include "actors/resend_log.h"
#include "unthrottle/messages.pb.h"

namespace unthrottle::actors {

// Why `saved` is not a state of this actor (another run, actor id, environment, spaces or
// number of environments: the last such difference found), or nullopt.
std::optional<std::string> SavedStateMisfit(const state::ActorState& saved,
                                            const std::string& run_id, uint32_t actor_id,
                                            const EnvSpec& spec, int num_envs);

// How an actor continues from `saved` when the replay holds `have` of its transitions.
struct Resumption {
  ResendLog log{ActorCore::kResendLogBytes};  // the batches the replay had not acknowledged
  std::vector<msg::TransitionBatch> missing;  // what the replay lacks of them, oldest first
};
// nullopt when the state does not fit the replay: it holds more than the state sent, or fewer
// and the unacknowledged batches do not bring it up to them (or do not add up to the state's
// count).
std::optional<Resumption> PlanResume(const state::ActorState& saved, uint64_t have);

// The state to save of an actor with `core`'s counts and resend log, `collector` and
// `episodes` ended, acting with `policy` (when it has one), for `run_id`. Throws what
// CollectorStateToProto throws.
state::ActorState MakeSavedState(const std::string& run_id, uint32_t actor_id, const EnvSpec& spec,
                                 const ActorCore& core, const Collector::State& collector,
                                 uint64_t episodes,
                                 const std::optional<msg::PolicyWeights>& policy);

}  // namespace unthrottle::actors
