#pragma once
// Finding the runs to watch from their run folders (deploy/run_folder.h).
//
// Why folders and not DDS: every run has its own discovery tag (proto/wire/domain_config.h),
// so a participant sees only the participants of its own run, not even their announcements;
// there is no DDS-level list of runs to ask, by design (that tag is what keeps runs isolated).
// The run ids are on disk instead: each run folder's run_info.txt starts with "run_id: <id>"
// and its config.txtpb holds the resolved config (DDS profile, peers and domain, the step
// budget, the replay ratio, the number of actors). A run on another host, whose folder is not
// here, is watched by naming its id (--run-id).

#include <chrono>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "unthrottle/config.pb.h"

namespace unthrottle::monitor {

struct RunFolder {
  std::string run_id;
  std::filesystem::path dir;
  std::optional<config::RunConfig> config;  // nullopt when config.txtpb is missing
  // When this launch of the run started: run_info.txt's last "resumed:", else its "started:"
  // (if it parses).
  std::optional<std::chrono::system_clock::time_point> started;
  // Seconds since the newest write to stats.jsonl, curve.csv, run_info.txt or logs/* (a
  // running launcher appends to stats.jsonl every few seconds).
  double idle_s = 0;
};

// The run folder `dir`. Throws std::runtime_error naming the file when run_info.txt is
// missing or has no run id, or config.txtpb does not parse.
RunFolder ReadRunFolder(const std::filesystem::path& dir);

// Run folders at or below `root`, at most 4 levels down (runs/<run>, studies/<study>/runs/<run>
// below a project folder), not looking inside run folders or hidden folders; unreadable ones
// are skipped. A root that does not exist has none. Sorted by run id.
std::vector<RunFolder> FindRunFolders(const std::filesystem::path& root);

}  // namespace unthrottle::monitor
