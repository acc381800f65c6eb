#include "tools/study/series.h"

#include <fmt/format.h>

#include <map>
#include <utility>

#include "tools/study/paired_stats.h"
#include "tools/study/text_file.h"

namespace unthrottle::study {
std::vector<SeriesPoint> ComputeSeries(const std::vector<RunCurve>& runs) {
  struct Values {
    std::vector<double> returns, sat_fracs;
  };
  std::map<std::pair<std::string, int64_t>, Values> by_step;
  for (const RunCurve& run : runs) {
    for (const CurvePoint& point : run.points) {
      Values& values = by_step[{run.arm, point.step}];
      values.returns.push_back(point.ret);
      values.sat_fracs.push_back(point.sat_frac);
    }
  }
  std::vector<SeriesPoint> series;
  for (const auto& [key, values] : by_step) {
    SeriesPoint point;
    point.arm = key.first;
    point.step = key.second;
    point.seeds = static_cast<int>(values.returns.size());
    std::tie(point.return_mean, point.return_se) = MeanAndStandardError(values.returns);
    std::tie(point.sat_frac_mean, point.sat_frac_se) = MeanAndStandardError(values.sat_fracs);
    series.push_back(point);
  }
  return series;
}

void WriteSeries(const std::filesystem::path& path, const std::vector<SeriesPoint>& series) {
  std::string text = std::string(kSeriesHeader) + "\n";
  for (const SeriesPoint& p : series) {
    text += fmt::format("{},{},{},{},{},{},{}\n", p.arm, p.step, p.seeds, p.return_mean,
                        p.return_se, p.sat_frac_mean, p.sat_frac_se);
  }
  WriteTextFile(path, text);
}

}  // namespace unthrottle::study
