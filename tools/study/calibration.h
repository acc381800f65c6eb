#pragma once
// The toy's calibration table as text: `unthrottle calibrate`, and the head of every report.

#include <ostream>
#include <string>
#include <vector>

#include "actors/envs/toy/reference_controller.h"

namespace unthrottle::study {

// One row per cap: the cap and its return (minus the mean number of steps).
std::string FormatCalibrationTable(const std::vector<actors::CalibrationPoint>& table);

// Prints the table of the switching law for caps 1.0, 0.9, 0.7, 0.5, 0.3 on the 44-start
// grid. Returns 0 (the exit status of `unthrottle calibrate`).
int RunCalibrate(std::ostream& out);

}  // namespace unthrottle::study
