#include "actors/actor_state_store.h"

#include <spdlog/spdlog.h>

#include <optional>
#include <stdexcept>
#include <utility>

#include "actors/actor_state_file.h"

namespace unthrottle::actors {

bool RestoreFromRunFolder(const std::filesystem::path& run_dir, Actor& actor) {
  const std::filesystem::path path = ActorStatePath(run_dir, actor.actor_id());
  std::optional<state::ActorState> saved;
  try {
    saved = ReadActorState(path);
  } catch (const std::runtime_error& error) {
    spdlog::error("{}: ignoring the saved state: {}", actor.name(), error.what());
  }
  if (!saved) {
    spdlog::info("{}: no saved state in {}; continuing from what the replay holds", actor.name(),
                 path.string());
    return false;
  }
  actor.Restore(std::move(*saved), path.string());
  return true;
}

bool SaveToRunFolder(const std::filesystem::path& run_dir, const Actor& actor) {
  const std::filesystem::path path = ActorStatePath(run_dir, actor.actor_id());
  try {
    const std::optional<state::ActorState> saved = actor.SavedState();
    if (!saved) {
      spdlog::info("{}: nothing to save before the replay's first credit", actor.name());
      return false;
    }
    WriteActorState(*saved, path);
  } catch (const std::exception& error) {
    spdlog::error("{}: state not saved: {}", actor.name(), error.what());
    return false;
  }
  spdlog::info("{}: state saved to {}", actor.name(), path.string());
  return true;
}

}  // namespace unthrottle::actors
