#pragma once
// The evaluation curve a run folder holds so far (<run_dir>/curve.csv, appended by the
// evaluator: "step,update,final,<metric>,..." then one row per evaluation), so that a monitor
// that joins late still shows the whole curve: eval_results is volatile and a late reader
// never gets what was published before it.

#include <filesystem>
#include <vector>

#include "unthrottle/messages.pb.h"

namespace unthrottle::monitor {

// The curve's rows as EvalResults (env_step, update, final, metrics). No file: none. Rows
// that do not parse (the last one may be half-written) are skipped. Never writes: the
// evaluator of a live run may be appending that last row right now.
std::vector<msg::EvalResult> ReadCurveFile(const std::filesystem::path& run_dir);

}  // namespace unthrottle::monitor
