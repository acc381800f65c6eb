#pragma once
// The driving study's learning curves: every evaluation of every fine-tuning run, one CSV
// row each, `setting,arm,seed,step` and then the metrics of kDriveMetrics.

#include <cstdint>
#include <filesystem>
#include <istream>
#include <string>
#include <vector>

#include "unthrottle/messages.pb.h"

namespace unthrottle::study {

// The evaluator's metrics the driving study keeps, in CSV order (actors/evaluation.h).
inline const std::vector<std::string> kDriveMetrics = {
    "return", "success_rate", "collision_rate", "out_of_road_rate", "mean_abs_action", "sat_frac"};
// How many of kDriveMetrics are outcomes (the report's tables); the rest is mechanism.
inline constexpr int kDriveOutcomeMetrics = 4;

struct DrivePoint {
  std::string setting;  // "d0.3-auto"
  std::string arm;      // "baseline", "bypass"
  uint64_t seed = 0;
  int64_t step = 0;            // environment steps when the evaluated policy was published
  std::vector<double> values;  // kDriveMetrics.size(), in that order
};

// Throws std::invalid_argument naming a metric the result lacks.
DrivePoint DrivePointFromEval(const std::string& setting, const std::string& arm, uint64_t seed,
                              const msg::EvalResult& eval);

// Throws std::runtime_error "source:line: ..." naming the column (csv.h conventions).
std::vector<DrivePoint> ParseDriveCurves(std::istream& in, const std::string& source);
std::vector<DrivePoint> ReadDriveCurves(const std::filesystem::path& path);

// Written atomically. Throws std::invalid_argument for a setting or arm name that is empty
// or holds a comma or line break, or a point without every metric; std::runtime_error when
// the file cannot be written.
void WriteDriveCurves(const std::filesystem::path& path, const std::vector<DrivePoint>& points);

}  // namespace unthrottle::study
