#pragma once
// Replay snapshots on disk: the table's columns and all bookkeeping, so a restarted replay
// resumes where a snapshot left it (same rows, same sampler stream, same credits).
//
// Layout, one folder per snapshot, numbered in the order taken:
//   <snapshots_dir>/snapshot-00000007/
//     <column>.zst   one zstd frame (with content checksum) per table column, slots [0, size)
//     header.zst     replay.snapshot.Header (snapshot_header.proto), zstd with checksum
//     COMPLETE       the marker, written last, once every file above is on disk (fsync)
// A folder without COMPLETE is a snapshot cut short (crash, SIGKILL, full disk) and is never
// restored from; a corrupt file in a complete one fails the zstd checksum or the size checks.
//
// Cost: O(size * row bytes) to write or read, with zstd level 1 (a few hundred MB/s); the
// writer blocks its caller for that long.

#include <filesystem>
#include <optional>
#include <stdexcept>
#include <vector>

#include "replay/replay_core.h"
#include "unthrottle/config.pb.h"

namespace unthrottle::replay {

class SnapshotError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Where a run keeps its replay snapshots: <run_dir>/replay_snapshots.
std::filesystem::path SnapshotsDir(const std::filesystem::path& run_dir);

// Writes `core` as a new snapshot numbered one past the highest folder in `snapshots_dir`
// (created if missing) and returns its folder. Then keeps the newest `keep_complete` (>= 1)
// complete snapshots and deletes older ones, complete or not; a failure to delete is only
// logged. Throws SnapshotError naming the file that could not be written; the folder is then
// left without its marker.
std::filesystem::path WriteSnapshot(const ReplayCore& core,
                                    const std::filesystem::path& snapshots_dir,
                                    int keep_complete = 2);

// The complete snapshots in `snapshots_dir`, newest first; empty when the folder is missing.
std::vector<std::filesystem::path> CompleteSnapshots(const std::filesystem::path& snapshots_dir);

// A core built from `config` holding what `snapshot` holds. Throws SnapshotError naming the
// file and the problem: no marker, unreadable or corrupt file, a column of the wrong size, or
// a snapshot of another table shape (capacity, obs_dim, act_dim, num_actors).
ReplayCore LoadSnapshot(const std::filesystem::path& snapshot, const config::RunConfig& config);

struct RestoredReplay {
  ReplayCore core;
  std::filesystem::path snapshot;
};

// Loads the newest complete snapshot that loads; each one that fails is logged with its
// error and the next older one is tried. nullopt when there is no complete snapshot; throws
// SnapshotError listing the errors when there are some but none loads.
std::optional<RestoredReplay> RestoreNewest(const std::filesystem::path& snapshots_dir,
                                            const config::RunConfig& config);

}  // namespace unthrottle::replay
