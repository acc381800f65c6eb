#pragma once
// The figures' data: mean and standard error over seeds of return and sat_frac at each
// evaluation step of each arm, written beside the figures as series.csv.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "tools/study/run_metrics.h"

namespace unthrottle::study {

inline constexpr char kSeriesHeader[] =
    "arm,step,seeds,return_mean,return_se,sat_frac_mean,sat_frac_se";

struct SeriesPoint {
  std::string arm;
  int64_t step = 0;
  int seeds = 0;  // runs of the arm with an evaluation at this step
  double return_mean = 0;
  double return_se = 0;  // sample standard deviation / sqrt(seeds); 0 for one seed
  double sat_frac_mean = 0;
  double sat_frac_se = 0;
};

// Ordered by arm, then step.
std::vector<SeriesPoint> ComputeSeries(const std::vector<RunCurve>& runs);

// Throws std::runtime_error when the file cannot be written.
void WriteSeries(const std::filesystem::path& path, const std::vector<SeriesPoint>& series);

}  // namespace unthrottle::study
