#include "tools/study/study_spec.h"

#include <google/protobuf/io/tokenizer.h>
#include <google/protobuf/text_format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>

#include "tools/study/text_file.h"

namespace unthrottle::study {
namespace {

class FirstError : public google::protobuf::io::ErrorCollector {
 public:
  // Lines and columns from the tokenizer are zero-based.
  void AddError(int line, int column, const std::string& message) override {
    if (!error_)
      error_ = std::to_string(line + 1) + ":" + std::to_string(column + 1) + ": " + message;
  }
  const std::optional<std::string>& error() const { return error_; }

 private:
  std::optional<std::string> error_;
};

}  // namespace

StudySpec LoadStudySpec(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path.string() + ": cannot open the study description");
  std::stringstream text;
  text << in.rdbuf();
  StudySpec spec;
  FirstError errors;
  google::protobuf::TextFormat::Parser parser;
  parser.RecordErrorsTo(&errors);
  if (!parser.ParseFromString(text.str(), &spec)) {
    throw std::runtime_error(path.string() + ":" + errors.error().value_or("does not parse"));
  }
  return spec;
}

void SaveStudySpec(const std::filesystem::path& path, const StudySpec& spec) {
  std::string text;
  google::protobuf::TextFormat::PrintToString(spec, &text);
  WriteTextFile(path, text);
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
