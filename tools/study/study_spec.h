#pragma once
// A study folder's description (study.proto) and the plan a report follows: which arms are
// compared with the baseline, at which budget and threshold.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "tools/study/curves.h"
#include "tools/study/study.pb.h"

namespace unthrottle::study {

inline constexpr char kBaselineArm[] = "baseline";
inline constexpr char kStudySpecFile[] = "study.txtpb";

// Throws std::runtime_error "path:line:column: ..." for a file that does not parse.
StudySpec LoadStudySpec(const std::filesystem::path& path);
// Text format, written atomically. Throws std::runtime_error when it cannot be written.
void SaveStudySpec(const std::filesystem::path& path, const StudySpec& spec);

struct StudyPlan {
  int64_t budget = 0;
  double return_threshold = 0;
  std::vector<std::string> bypass_arms;
};

// The spec's fields with their defaults filled in from `curves`. Throws std::runtime_error
// (prefixed with `source`) when there are no curves, the budget is not positive or an evaluation
// lies past it, the threshold is not finite, a listed arm has no runs, or there is a bypass arm but
// no baseline runs.
StudyPlan PlanStudy(const StudySpec& spec, const std::vector<CurvePoint>& curves,
                    const std::string& source);

}  // namespace unthrottle::study
