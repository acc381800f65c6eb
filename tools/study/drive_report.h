#pragma once
// The driving study's report (issue 8, "Report"): per setting and arm the means of the last
// evaluations, the paired difference series bypass - baseline over the evaluations after the
// warm-up (its mean and t, a ranking signal), the blame shares and the bypass diagnostics
// over training; plus one figure per setting of its last evaluation snapshots.
//
// A study folder holds drive_study.txtpb (drive_study.proto), curves.csv (drive_curves.h)
// and training.csv (training_stats.h); the report writes report.txt, last_evaluations.csv
// (the figures' data) and figure_<setting>.png.

#include <filesystem>
#include <string>
#include <vector>

#include "tools/study/drive_curves.h"
#include "tools/study/drive_study.pb.h"
#include "tools/study/report.h"
#include "tools/study/training_stats.h"

namespace unthrottle::study {

inline constexpr char kDriveSpecFile[] = "drive_study.txtpb";
inline constexpr char kDriveCurvesFile[] = "curves.csv";
inline constexpr char kTrainingFile[] = "training.csv";
inline constexpr char kLastEvaluationsFile[] = "last_evaluations.csv";
inline constexpr char kDriveBaselineArm[] = "baseline";
inline constexpr char kDriveBypassArm[] = "bypass";

// Throws std::runtime_error "path:line:column: ..." for a file that does not parse.
DriveStudySpec LoadDriveStudySpec(const std::filesystem::path& path);
// Text format, written atomically.
void SaveDriveStudySpec(const std::filesystem::path& path, const DriveStudySpec& spec);

// The report's text. Settings in spec order, then any other setting of `curves` by name.
// Throws std::invalid_argument when there are no curves.
std::string FormatDriveReport(const std::vector<DrivePoint>& curves,
                              const std::vector<TrainingValue>& training,
                              const DriveStudySpec& spec);

// Regenerates report.txt, last_evaluations.csv (StudyReportFiles::series) and the figures
// from the folder's drive_study.txtpb, curves.csv and (when present) training.csv. Throws
// std::runtime_error naming the file when an input is missing or malformed; nothing is
// written then. `unthrottle report DIR` (RunReport) comes here for a driving study.
StudyReportFiles WriteDriveReport(const std::filesystem::path& study_dir);

// True when `study_dir` holds a driving study (its drive_study.txtpb).
bool IsDriveStudy(const std::filesystem::path& study_dir);

}  // namespace unthrottle::study
