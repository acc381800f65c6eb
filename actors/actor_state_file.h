#pragma once
// An actor's resume state in the run folder: <run_dir>/actor_state/actor-<id>.state, one
// actors::state::ActorState protobuf (actors/actor_state.proto). It is written through
// WriteFileDurably, so the file exists only whole: its atomic rename is the marker, and a
// half-written state is never read. Each cut replaces the previous one.
//
// Format 1 grew two fields per environment (EnvSlot.episode, EnvSlot.held: the running
// episode's seed and actions, the blame window's held transitions). A state written before
// them still reads and resumes as it did then: environments that cannot save their episode
// start fresh ones, and there is nothing held (those actors sent their windows at the cut).

#include <cstdint>
#include <filesystem>
#include <optional>

#include "actors/actor_state.pb.h"
#include "actors/collector.h"

namespace unthrottle::actors {

inline constexpr uint32_t kActorStateFormat = 1;

std::filesystem::path ActorStatePath(const std::filesystem::path& run_dir, uint32_t actor_id);

// Throws std::runtime_error naming the path when it cannot be written.
void WriteActorState(const state::ActorState& state, const std::filesystem::path& path);
// nullopt when there is no file; throws std::runtime_error naming the path when it cannot be
// read, does not parse or has another format version.
std::optional<state::ActorState> ReadActorState(const std::filesystem::path& path);

// The collector's part of the state, both ways. FromProto throws std::invalid_argument naming
// the field when a random generator's state or a held transition is malformed.
void CollectorStateToProto(const Collector::State& collector, state::ActorState* out);
Collector::State CollectorStateFromProto(const state::ActorState& saved);

}  // namespace unthrottle::actors
