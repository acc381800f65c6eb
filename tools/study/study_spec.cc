#include "tools/study/study_spec.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <stdexcept>

#include "tools/study/text_proto.h"

namespace unthrottle::study {

StudySpec LoadStudySpec(const std::filesystem::path& path) {
  StudySpec spec;
  ReadTextProto(path, "the study description", &spec);
  return spec;
}

void SaveStudySpec(const std::filesystem::path& path, const StudySpec& spec) {
  WriteTextProto(path, spec);
}

StudyPlan PlanStudy(const StudySpec& spec, const std::vector<CurvePoint>& curves,
                    const std::string& source) {
  if (curves.empty()) throw std::runtime_error(source + ": no evaluations");
  StudyPlan plan;
  std::set<std::string> arms;
  int64_t last_step = 0;
  for (const CurvePoint& point : curves) {
    arms.insert(point.arm);
    last_step = std::max(last_step, point.step);
  }

  plan.budget = spec.has_budget() ? spec.budget() : last_step;
  if (plan.budget <= 0) {
    throw std::runtime_error(source + ": budget must be positive (got " +
                             std::to_string(plan.budget) + ")");
  }
  for (const CurvePoint& point : curves) {
    if (point.step > plan.budget) {
      throw std::runtime_error(source + ": seed " + std::to_string(point.seed) + " of arm '" +
                               point.arm + "' has an evaluation at step " +
                               std::to_string(point.step) + ", past the budget " +
                               std::to_string(plan.budget));
    }
  }
  plan.return_threshold = spec.return_threshold();
  if (!std::isfinite(plan.return_threshold)) {
    throw std::runtime_error(source + ": return_threshold must be finite");
  }

  if (spec.bypass_arms_size() > 0) {
    for (const std::string& arm : spec.bypass_arms()) {
      if (arm == kBaselineArm) {
        throw std::runtime_error(source + ": bypass_arms lists the baseline arm itself");
      }
      if (!arms.count(arm)) {
        throw std::runtime_error(source + ": bypass arm '" + arm + "' has no runs in the curves");
      }
      plan.bypass_arms.push_back(arm);
    }
  } else {
    for (const char* known : {"gated", "ungated"}) {
      if (arms.count(known)) plan.bypass_arms.push_back(known);
    }
    for (const std::string& arm : arms) {
      if (arm != kBaselineArm && arm != "gated" && arm != "ungated")
        plan.bypass_arms.push_back(arm);
    }
  }
  if (!plan.bypass_arms.empty() && !arms.count(kBaselineArm)) {
    throw std::runtime_error(source + ": no runs of the arm 'baseline' to compare '" +
                             plan.bypass_arms.front() + "' with");
  }
  return plan;
}

}  // namespace unthrottle::study
