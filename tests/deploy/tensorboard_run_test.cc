// TensorBoard scalars of real toy runs through the launcher (deploy/tensorboard/run_recorder.h):
// the event file reads back with the test's own reader (framing, both CRCs, every record an
// Event) and its scalars are the values of stats.jsonl and curve.csv at the same steps; a
// suspended run whose file was cut inside a record resumes and appends whole records after the
// last whole one; process mode records the same; log.tensorboard=false writes none;
// `unthrottle plot` draws every panel.

#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <regex>

#include "common/child_process.h"
#include "common/run_config.h"
#include "common/this_binary.h"
#include "deploy/curve_file.h"
#include "deploy/launcher.h"
#include "tests/deploy/run_test_util.h"
#include "tests/deploy/tfrecord_test_reader.h"

namespace unthrottle::deploy {
namespace {

namespace fs = std::filesystem;
using testing::DecodeAll;
using testing::DecodedEvent;
using testing::ReadBytes;
using testing::ReadFile;
using testing::ReadTfRecords;
using testing::SeriesOf;
using testing::SmallToyRun;
using testing::TagSeries;
using testing::TempDir;

constexpr uint64_t kSeed = 3;

// The one file in <run_dir>/tb, listed without the writer's code.
fs::path OnlyEventFile(const fs::path& run_dir) {
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(run_dir / "tb")) files.push_back(entry.path());
  if (files.size() != 1)
    throw std::runtime_error(std::to_string(files.size()) + " files in " + run_dir.string() +
                             "/tb");
  return files[0];
}

constexpr int64_t kRunSteps = 10000;
constexpr int64_t kRunEvalEvery = 2500;

// The bypass arm (so that every diagnostic is there), run once for the tests that read it:
// long enough (a few seconds) for each role to publish several stats, about one a second.
const fs::path& FinishedRun() {
  static TempDir dir("tb-run");
  static const fs::path run_dir = [] {
    LaunchOptions options;
    options.config = SmallToyRun(kSeed, kRunSteps, "embedded");
    options.config.mutable_eval()->set_eval_every(kRunEvalEvery);
    options.config.mutable_sac()->set_bypass_off(false);
    options.config.mutable_sac()->clear_hidden();  // the default 64 x 64
    options.config.mutable_sac()->set_batch_size(256);
    options.run_dir = dir.path() / "run";
    if (!LaunchRun(options).completed) throw std::runtime_error("the toy run did not complete");
    return options.run_dir;
  }();
  return run_dir;
}

TagSeries FinishedRunSeries() {
  return SeriesOf(DecodeAll(ReadTfRecords(ReadBytes(OnlyEventFile(FinishedRun()))).records));
}

struct StatsLine {
  std::string sender;
  msg::Stats stats;
};

std::vector<StatsLine> ReadStatsLog(const fs::path& path) {
  std::vector<StatsLine> lines;
  std::istringstream in(ReadFile(path));
  std::string line;
  const std::regex shape(R"re(\{"sender":"([^"]+)","stats":(.*)\})re");
  while (std::getline(in, line)) {
    std::smatch match;
    if (!std::regex_match(line, match, shape))
      throw std::runtime_error("not a stats line: " + line);
    StatsLine& parsed = lines.emplace_back();
    parsed.sender = match[1];
    if (!google::protobuf::util::JsonStringToMessage(match[2].str(), &parsed.stats).ok())
      throw std::runtime_error("stats do not parse: " + line);
  }
  return lines;
}

double Value(const msg::Stats& stats, const std::string& key) { return stats.values().at(key); }

TEST(TensorboardRun, EventFileReadsBackWithAnIndependentReader) {
  const fs::path file = OnlyEventFile(FinishedRun());
  char host[256] = {};
  gethostname(host, sizeof(host) - 1);
  EXPECT_TRUE(std::regex_match(file.filename().string(),
                               std::regex(R"(events\.out\.tfevents\.\d+\.)" + std::string(host))))
      << file;
  const std::string bytes = ReadBytes(file);
  const auto read = ReadTfRecords(bytes);
  EXPECT_EQ(read.stopped, "");
  EXPECT_EQ(read.whole_bytes, bytes.size());
  const std::vector<DecodedEvent> events = DecodeAll(read.records);
  ASSERT_GT(events.size(), 10u);
  EXPECT_EQ(events[0].file_version, "brain.Event:2");
  for (size_t i = 1; i < events.size(); ++i) {
    EXPECT_FALSE(events[i].file_version) << "record " << i;
    EXPECT_TRUE(events[i].has_summary && !events[i].scalars.empty()) << "record " << i;
    EXPECT_GE(events[i].step, 0);
    EXPECT_LE(events[i].step, kRunSteps);
  }
  EXPECT_NE(ReadFile(FinishedRun() / "config.txtpb").find("log {\n  tensorboard: true\n}"),
            std::string::npos);
}

TEST(TensorboardRun, ScalarsAreTheStatsLogAndCurveValuesAtTheSameSteps) {
  const TagSeries series = FinishedRunSeries();
  const std::vector<StatsLine> log = ReadStatsLog(FinishedRun() / "stats.jsonl");

  // The learner's at its env_steps, the replay's at its collected_total, every value; the
  // replay's rates between consecutive stats.
  TagSeries expected;
  const msg::Stats* last_replay = nullptr;
  for (const StatsLine& line : log) {
    if (line.sender != "learner" && line.sender != "replay") continue;
    const auto step = static_cast<int64_t>(
        Value(line.stats, line.sender == "learner" ? "env_steps" : "collected_total"));
    for (const auto& [key, value] : line.stats.values())
      expected[line.sender + "/" + key].emplace_back(step, static_cast<float>(value));
    if (line.sender != "replay") continue;
    if (last_replay) {
      const double span = line.stats.wall_time_s() - last_replay->wall_time_s();
      ASSERT_GT(span, 0);
      for (const auto& [rate, counter] :
           std::map<std::string, std::string>{{"collected_per_s", "collected_total"},
                                              {"inserted_per_s", "inserted_total"},
                                              {"served_per_s", "served"}})
        expected["replay/" + rate].emplace_back(
            step,
            static_cast<float>((Value(line.stats, counter) - Value(*last_replay, counter)) / span));
    }
    last_replay = &line.stats;
  }
  for (const char* tag : {"learner/critic_loss", "learner/actor_loss", "learner/alpha",
                          "learner/bypass_grad_ratio", "learner/sat_frac/0", "learner/mask_frac/0",
                          "replay/measured_ratio", "replay/size", "replay/inserted_per_s"})
    EXPECT_FALSE(expected[tag].empty()) << tag << " is not in the stats log";
  EXPECT_GE(expected["learner/critic_loss"].size(), 2u) << "a run too short to compare much";
  for (const auto& [tag, points] : expected) {
    ASSERT_TRUE(series.count(tag)) << tag;
    EXPECT_EQ(series.at(tag), points) << tag;
  }

  // TensorBoard draws each tag in step order; ours come in it.
  for (const auto& [tag, points] : series)
    for (size_t i = 1; i < points.size(); ++i)
      ASSERT_LE(points[i - 1].first, points[i].first) << tag << " point " << i;

  // The actor's values in order, at no fewer steps than it had taken.
  std::vector<std::pair<double, float>> actor;  // (actor_steps, steps_per_s)
  for (const StatsLine& line : log)
    if (line.sender == "actor/0")
      actor.emplace_back(Value(line.stats, "actor_steps"), Value(line.stats, "steps_per_s"));
  const auto& recorded = series.at("actor/0/steps_per_s");
  ASSERT_EQ(recorded.size(), actor.size());
  for (size_t i = 0; i < actor.size(); ++i) {
    EXPECT_EQ(recorded[i].second, actor[i].second) << i;
    EXPECT_GE(recorded[i].first, actor[i].first) << i;
  }

  // Every evaluation metric at its step, to the curve's 10 significant digits.
  const Curve curve = ReadCurve(FinishedRun() / "curve.csv");
  ASSERT_EQ(curve.rows.size(), static_cast<size_t>(kRunSteps / kRunEvalEvery));
  for (const std::string& metric : curve.columns) {
    const auto& points = series.at("eval/" + metric);
    ASSERT_EQ(points.size(), curve.rows.size()) << metric;
    for (size_t i = 0; i < points.size(); ++i) {
      EXPECT_EQ(points[i].first, static_cast<int64_t>(curve.rows[i].env_step())) << metric;
      EXPECT_FLOAT_EQ(points[i].second, curve.rows[i].metrics().at(metric)) << metric;
    }
  }
}

TEST(TensorboardRun, EveryTrainingEpisodeIsRecorded) {
  const TagSeries series = FinishedRunSeries();
  double episodes = 0;
  for (const StatsLine& line : ReadStatsLog(FinishedRun() / "stats.jsonl"))
    if (line.sender == "actor/0") episodes = Value(line.stats, "episodes");
  ASSERT_GT(episodes, 0);
  for (const char* tag : {"episode/train_return", "episode/score", "episode/length"})
    EXPECT_EQ(series.at(tag).size(), static_cast<size_t>(episodes)) << tag;
}

// Which tags each panel of plot_run.py draws.
bool PanelDraws(const std::string& title, const std::string& tag) {
  static const std::map<std::string, std::string> exact = {
      {"evaluation return", "eval/return"},
      {"training episode return", "episode/train_return"},
      {"critic loss", "learner/critic_loss"},
      {"actor loss", "learner/actor_loss"},
      {"alpha", "learner/alpha"},
      {"bypass_grad_ratio", "learner/bypass_grad_ratio"}};
  static const std::map<std::string, std::string> per_dimension = {
      {"sat_frac per dimension", "learner/sat_frac/"},
      {"mask_frac per dimension", "learner/mask_frac/"},
      {"w_mean per dimension", "learner/w_mean/"},
      {"|w| per dimension", "learner/w_abs/"},
      {"into_wall_frac per dimension", "learner/into_wall_frac/"}};
  if (title == "other evaluation metrics")
    return tag.rfind("eval/", 0) == 0 && tag != "eval/return";
  if (exact.count(title)) return exact.at(title) == tag;
  const std::string& prefix = per_dimension.at(title);
  return tag.rfind(prefix, 0) == 0 &&
         tag.find_first_not_of("0123456789", prefix.size()) == std::string::npos;
}

TEST(TensorboardRun, PlotDrawsEveryPanelFromTheEventFile) {
  TempDir out("tb-plot");
  const fs::path cli = ThisBinaryDir() / "unthrottle";
  const fs::path panels = out.path() / "panels.json";
  ChildProcess plot(
      {cli.string(), "plot", FinishedRun().string(), "--panels-out", panels.string()});
  const ChildProcess::Outcome outcome = plot.Finish(std::chrono::seconds(120));
  ASSERT_EQ(outcome.status, 0) << outcome.output;
  EXPECT_NE(outcome.output.find("wrote " + (FinishedRun() / "curves.png").string()),
            std::string::npos)
      << outcome.output;

  const std::string png = ReadBytes(FinishedRun() / "curves.png");
  ASSERT_GT(png.size(), 24u);
  EXPECT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  EXPECT_EQ(png.substr(12, 4), "IHDR");
  const auto big_endian = [&](size_t at) {
    uint32_t value = 0;
    for (size_t i = 0; i < 4; ++i) value = (value << 8) | static_cast<uint8_t>(png[at + i]);
    return value;
  };
  EXPECT_GE(big_endian(16), 1000u) << "width: four panels a row";
  EXPECT_GE(big_endian(20), 600u) << "height: three rows";

  google::protobuf::Struct figure;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(ReadFile(panels), &figure).ok())
      << ReadFile(panels);
  const TagSeries series = FinishedRunSeries();
  std::vector<std::string> titles;
  for (const auto& panel : figure.fields().at("panels").list_value().values()) {
    const std::string title = panel.struct_value().fields().at("title").string_value();
    titles.push_back(title);
    std::map<std::string, double> drawn, expected;
    for (const auto& [tag, points] :
         panel.struct_value().fields().at("points").struct_value().fields())
      drawn[tag] = points.number_value();
    for (const auto& [tag, points] : series)
      if (PanelDraws(title, tag)) expected[tag] = static_cast<double>(points.size());
    EXPECT_EQ(drawn, expected) << title;
    if (title.find("w_mean") == std::string::npos && title.find("|w|") == std::string::npos &&
        title.find("into_wall") == std::string::npos)  // only where some row was masked
      EXPECT_FALSE(drawn.empty()) << title << " drew nothing";
  }
  const std::vector<std::string> expected_titles = {"evaluation return",
                                                    "other evaluation metrics",
                                                    "training episode return",
                                                    "critic loss",
                                                    "actor loss",
                                                    "alpha",
                                                    "bypass_grad_ratio",
                                                    "sat_frac per dimension",
                                                    "mask_frac per dimension",
                                                    "w_mean per dimension",
                                                    "|w| per dimension",
                                                    "into_wall_frac per dimension"};
  EXPECT_EQ(titles, expected_titles);
}

TEST(TensorboardRun, ASuspendedRunWhoseFileWasCutInsideARecordResumesAppendingWholeRecords) {
  TempDir dir("tb-resume");
  std::atomic<bool> interrupt{false};
  LaunchOptions options;
  options.config = SmallToyRun(kSeed, /*steps=*/1500, "embedded");
  options.run_dir = dir.path() / "run";
  options.interrupt = &interrupt;
  options.on_progress = [&](const RunProgress& progress) {
    if (progress.last_eval && progress.last_eval->env_step() >= 800) interrupt = true;
  };
  ASSERT_TRUE(LaunchRun(options).suspended);

  // A writer killed in the middle of its last write.
  const fs::path file = OnlyEventFile(options.run_dir);
  const std::string before = ReadBytes(file);
  const size_t whole_records = ReadTfRecords(before).records.size();
  fs::resize_file(file, before.size() - 5);
  const auto cut = ReadTfRecords(ReadBytes(file));
  EXPECT_EQ(cut.stopped, "truncated record");
  EXPECT_EQ(cut.records.size(), whole_records - 1) << "readable up to the last whole record";
  EXPECT_EQ(DecodeAll(cut.records).size(), cut.records.size());

  LaunchOptions resume;
  resume.resume = true;
  resume.run_dir = options.run_dir;
  ASSERT_TRUE(LaunchRun(resume).completed);
  EXPECT_EQ(OnlyEventFile(options.run_dir), file) << "the run goes on in its file";
  const std::string after = ReadBytes(file);
  const auto read = ReadTfRecords(after);
  EXPECT_EQ(read.stopped, "");
  EXPECT_EQ(read.whole_bytes, after.size());
  EXPECT_EQ(after.substr(0, cut.whole_bytes), before.substr(0, cut.whole_bytes));
  const std::vector<DecodedEvent> events = DecodeAll(read.records);
  ASSERT_GT(events.size(), whole_records);
  int versions = 0;
  for (const DecodedEvent& event : events) versions += event.file_version ? 1 : 0;
  EXPECT_EQ(versions, 1);
  std::vector<int64_t> eval_steps, curve_steps;
  const TagSeries series = SeriesOf(events);
  for (const auto& [step, value] : series.at("eval/return")) eval_steps.push_back(step);
  for (const msg::EvalResult& row : ReadCurve(options.run_dir / "curve.csv").rows)
    curve_steps.push_back(static_cast<int64_t>(row.env_step()));
  EXPECT_EQ(eval_steps, curve_steps);
  EXPECT_EQ(eval_steps, (std::vector<int64_t>{400, 800, 1200, 1500}));
}

TEST(TensorboardRun, AProcessModeRunRecordsEveryRolesScalarsToo) {
  TempDir dir("tb-process");
  LaunchOptions options;
  options.config = SmallToyRun(kSeed, /*steps=*/1200, "process");
  options.run_dir = dir.path() / "run";
  ASSERT_TRUE(LaunchRun(options).completed);
  const auto read = ReadTfRecords(ReadBytes(OnlyEventFile(options.run_dir)));
  EXPECT_EQ(read.stopped, "");
  const TagSeries series = SeriesOf(DecodeAll(read.records));
  for (const char* tag : {"learner/critic_loss", "replay/measured_ratio", "actor/0/steps_per_s",
                          "evaluator/evaluations", "episode/train_return", "eval/return"})
    EXPECT_TRUE(series.count(tag)) << tag;
  EXPECT_EQ(series.at("eval/return").size(), 3u);
}

TEST(TensorboardRun, LogTensorboardFalseWritesNoEventFiles) {
  TempDir dir("tb-off-run");
  LaunchOptions options;
  options.config = SmallToyRun(kSeed, /*steps=*/400, "embedded");
  ApplyOverrides({"log.tensorboard=false"}, options.config);
  options.run_dir = dir.path() / "run";
  ASSERT_TRUE(LaunchRun(options).completed);
  EXPECT_FALSE(fs::exists(options.run_dir / "tb"));
  EXPECT_NE(ReadFile(options.run_dir / "config.txtpb").find("tensorboard: false"),
            std::string::npos);
}

}  // namespace
}  // namespace unthrottle::deploy
