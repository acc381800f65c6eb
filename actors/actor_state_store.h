#pragma once
// An actor's resume state in the run folder as the actor role uses it (actor_service.h
// "Resume and faults"): read once when restoring, written at a cut or a stop. Neither failure
// ends the role: a state that cannot be read is logged and the actor continues from what the
// replay holds; a state that cannot be made or written is logged, and the next start
// continues from the replay. The file itself is actor_state_file.h. Without the wire.
//
// Cost: one file read (Restore) or one durable write (Save).

#include <filesystem>

#include "actors/actor.h"

namespace unthrottle::actors {

// Hands `actor` its saved state from <run_dir>/actor_state/actor-<id>.state (Actor::Restore,
// which still drops a state that does not fit). False, logged, when there is none or it
// cannot be read.
bool RestoreFromRunFolder(const std::filesystem::path& run_dir, Actor& actor);

// Writes `actor`'s state (Actor::SavedState; call after Actor::Suspend) to its file in
// `run_dir`, replacing the one there. False, logged, when there is none to save (no credit
// yet) or it cannot be made or written.
bool SaveToRunFolder(const std::filesystem::path& run_dir, const Actor& actor);

}  // namespace unthrottle::actors
