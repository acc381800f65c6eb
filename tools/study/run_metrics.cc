#include "tools/study/run_metrics.h"

#include <algorithm>
#include <map>
#include <stdexcept>
#include <utility>

namespace unthrottle::study {

std::vector<RunCurve> GroupRuns(const std::vector<CurvePoint>& points) {
  // Later rows overwrite earlier ones of the same step.
  std::map<std::pair<std::string, uint64_t>, std::map<int64_t, CurvePoint>> runs;
  for (const CurvePoint& point : points) runs[{point.arm, point.seed}][point.step] = point;
  std::vector<RunCurve> grouped;
  for (auto& [key, by_step] : runs) {
    RunCurve run{key.second, key.first, {}};
    for (auto& [step, point] : by_step) run.points.push_back(std::move(point));
    grouped.push_back(std::move(run));
  }
  return grouped;
}

RunMetrics ComputeRunMetrics(const RunCurve& run, int64_t budget, double threshold) {
  if (run.points.empty()) {
    throw std::invalid_argument("run of arm '" + run.arm + "', seed " + std::to_string(run.seed) +
                                " has no evaluations");
  }
  if (budget <= 0) throw std::invalid_argument("the budget must be positive");
  RunMetrics metrics;
  metrics.steps_to_threshold = static_cast<double>(budget);
  double return_sum = 0;
  for (const CurvePoint& point : run.points) {
    return_sum += point.ret;
    if (!metrics.reached_threshold && point.ret >= threshold) {
      metrics.steps_to_threshold = static_cast<double>(point.step);
      metrics.reached_threshold = 1;
    }
  }
  metrics.auc = return_sum / static_cast<double>(run.points.size());
  const CurvePoint& last = run.points.back();
  metrics.final_step = last.step;
  metrics.ret = last.ret;
  metrics.reach_rate = last.reach_rate;
  metrics.mean_abs_action = last.mean_abs_action;
  metrics.sat_frac = last.sat_frac;
  metrics.p95_abs_action = last.p95_abs_action;
  return metrics;
}

}  // namespace unthrottle::study
