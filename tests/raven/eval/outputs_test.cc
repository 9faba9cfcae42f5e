#include "raven/eval/outputs.h"

#include <sys/stat.h>

#include <fstream>
#include <sstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "eval_test_util.h"
#include "raven/eval/plots.h"

namespace raven::eval {
namespace {

using testing::AsDetections;
using testing::ScratchDir;
using testing::StandardDrive;
using ::testing::HasSubstr;
using ::testing::Not;

std::vector<PipelineReport> TwoPipelines() {
  const std::vector<TruthFrame> truth = StandardDrive();
  std::vector<PipelineReport> p;
  p.push_back({"raven", "raven.jsonl", Evaluate(truth, AsDetections(truth), EvalOptions{})});
  const auto biased = AsDetections(truth, [](Detection& d) {
    for (double& c : d.position_m) c *= 1.05;
  });
  p.push_back({"stopgo", "stopgo.jsonl", Evaluate(truth, biased, EvalOptions{})});
  return p;
}

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

TEST(EvalFormatTableTest, OnePipelineHasARowPerTargetAndAnOverallRow) {
  std::vector<PipelineReport> one = TwoPipelines();
  one.pop_back();
  const std::string table = FormatTable(one);
  const std::vector<std::string> lines = Lines(table);
  // Name line, header, 3 targets, overall, tolerances.
  ASSERT_EQ(lines.size(), 7u) << table;
  EXPECT_THAT(lines[0], HasSubstr("raven"));
  EXPECT_THAT(lines[1], HasSubstr("|er|%"));
  EXPECT_THAT(lines[2], HasSubstr("stop-1"));
  EXPECT_THAT(lines[2], HasSubstr("1.000"));
  EXPECT_THAT(lines[2], HasSubstr("0.00"));
  EXPECT_THAT(lines[5], HasSubstr("overall"));
  EXPECT_THAT(lines[5], HasSubstr("103"));
  EXPECT_THAT(lines[6], HasSubstr("1 px"));
  EXPECT_THAT(lines[6], HasSubstr("11 frames"));
}

TEST(EvalFormatTableTest, TwoPipelinesSideBySide) {
  const std::string table = FormatTable(TwoPipelines());
  const std::vector<std::string> lines = Lines(table);
  ASSERT_EQ(lines.size(), 7u) << table;
  EXPECT_THAT(lines[0], HasSubstr("raven"));
  EXPECT_THAT(lines[0], HasSubstr("stopgo"));
  // The name line puts stopgo's group after raven's.
  EXPECT_LT(lines[0].find("raven"), lines[0].find("stopgo"));
  // Each row carries both groups: the biased pipeline shows |er| 5.00 %.
  EXPECT_THAT(lines[2], HasSubstr("5.00"));
  EXPECT_EQ(std::count(lines[1].begin(), lines[1].end(), '|'), 2 + 2 * 12);  // 2 separators + |x| pairs
  // Aligned: every row as long as the header.
  for (size_t i = 1; i + 1 < lines.size(); ++i) EXPECT_EQ(lines[i].size(), lines[1].size()) << lines[i];
}

TEST(EvalMetricsJsonTest, HoldsTheExpectedKeysAndParses) {
  ScratchDir dir("metrics");
  const std::vector<PipelineReport> pipelines = TwoPipelines();
  WriteMetricsJson(dir.path() / "metrics.json", pipelines, "truth.jsonl");
  const nlohmann::json j = nlohmann::json::parse(testing::ReadAll(dir.path() / "metrics.json"));
  EXPECT_EQ(j["tool"], "raven eval");
  EXPECT_EQ(j["truth"], "truth.jsonl");
  EXPECT_EQ(j["options"]["disparity_tolerance_px"], 1.0);
  EXPECT_EQ(j["options"]["window_frames"], 11);
  EXPECT_EQ(j["options"]["containment"], 0.5);
  EXPECT_EQ(j["options"]["correspondence"], "disparity");
  ASSERT_EQ(j["pipelines"].size(), 2u);
  const nlohmann::json& p = j["pipelines"][1];
  EXPECT_EQ(p["name"], "stopgo");
  EXPECT_EQ(p["detections"], "stopgo.jsonl");
  EXPECT_EQ(p["phantoms"]["total"], 0);
  EXPECT_EQ(p["phantoms"]["per_frame"].size(), 40u);
  ASSERT_EQ(p["targets"].size(), 3u);
  const nlohmann::json& t = p["targets"][0];
  EXPECT_EQ(t["id"], "stop-1");
  EXPECT_EQ(t["label"], "stop");
  EXPECT_EQ(t["frames_present"], 40);
  EXPECT_EQ(t["confidence"], 1.0);
  EXPECT_NEAR(t["errors"]["range"]["bias"].get<double>(), 0.05, 1e-9);
  for (const char* key : {"count", "bias", "mean_abs", "rms", "median_abs"})
    EXPECT_TRUE(t["errors"]["width"].contains(key)) << key;
  ASSERT_EQ(t["series"].size(), 40u);
  const nlohmann::json& s = t["series"][0];
  for (const char* key : {"frame", "range_m", "normalized_distance", "selected", "detected",
                          "confidence", "ex", "ey", "ez", "er", "ew", "eh"})
    EXPECT_TRUE(s.contains(key)) << key;
  EXPECT_NEAR(s["er"].get<double>(), 0.05, 1e-9);
  EXPECT_TRUE(p["overall"]["confidence"].is_number());
  EXPECT_EQ(p["labels"].size(), 3u);
  // The summary table: 3 targets + overall per pipeline.
  ASSERT_EQ(j["summary"].size(), 8u);
  EXPECT_EQ(j["summary"][3]["row"], "overall");
  EXPECT_TRUE(j["summary"][3]["phantoms_per_frame"].is_number());
  // No temporary file left behind.
  size_t files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir.path())) files += e.is_regular_file();
  EXPECT_EQ(files, 1u);
}

TEST(EvalMetricsJsonTest, UndefinedValuesAreNull) {
  const std::vector<TruthFrame> truth = StandardDrive();
  std::vector<PipelineReport> p;
  p.push_back({"none", "none.jsonl", Evaluate(truth, {}, EvalOptions{})});
  const nlohmann::json j = MetricsJson(p, "t");
  const nlohmann::json& s = j["pipelines"][0]["targets"][0]["series"][0];
  EXPECT_TRUE(s["ex"].is_null());
  EXPECT_EQ(s["detected"], false);
  EXPECT_TRUE(j["pipelines"][0]["targets"][0]["errors"]["x"]["bias"].is_null());
  EXPECT_TRUE(j["pipelines"][0]["latency_ms"]["mean"].is_null());
  EXPECT_THAT(FormatTable(p), HasSubstr(" - "));
  EXPECT_THROW(MetricsJson({}, "t"), std::invalid_argument);
}

TEST(EvalReportHtmlTest, ShowsTolerancesTableAndPlots) {
  const std::vector<PipelineReport> pipelines = TwoPipelines();
  const std::vector<PlotFile> plots = {
      {"confidence_stop-1.png", "stop-1", "confidence", "Confidence in detection, stop-1 (stop)"},
      {"error_x_stop-1.png", "stop-1", "x", "Relative x error <&>"}};
  const std::string html = ReportHtml(pipelines, "drive/truth.jsonl", plots, "");
  EXPECT_THAT(html, HasSubstr("<!DOCTYPE html>"));
  EXPECT_THAT(html, HasSubstr("<img src=\"confidence_stop-1.png\""));
  EXPECT_THAT(html, HasSubstr("<img src=\"error_x_stop-1.png\""));
  EXPECT_THAT(html, HasSubstr("Relative x error &lt;&amp;&gt;"));
  EXPECT_THAT(html, Not(HasSubstr("<&>")));
  EXPECT_THAT(html, HasSubstr("raven"));
  EXPECT_THAT(html, HasSubstr("stopgo"));
  EXPECT_THAT(html, HasSubstr("Tolerances"));
  EXPECT_THAT(html, HasSubstr("1 px"));
  EXPECT_THAT(html, HasSubstr("vehicle-1"));
  EXPECT_THAT(html, HasSubstr("drive/truth.jsonl"));
  // Self-contained: no external resources.
  EXPECT_THAT(html, Not(HasSubstr("http")));
  EXPECT_THAT(ReportHtml(pipelines, "t", {}, "Plots skipped (--no-plots)."),
              HasSubstr("Plots skipped (--no-plots)."));
}

TEST(EvalPlotsTest, WritesValidPngsForEveryTarget) {
  if (FindExecutable("gnuplot").empty()) GTEST_SKIP() << "gnuplot is not installed: PNG check skipped";
  ScratchDir dir("plots");
  const std::vector<PipelineReport> pipelines = TwoPipelines();
  const PlotResult result = WritePlots(pipelines, dir.path());
  ASSERT_TRUE(result.gnuplot_found);
  ASSERT_EQ(result.files.size(), 3u * 6u);  // confidence + x, y, z, width, height per target
  EXPECT_EQ(result.files[0].file, "confidence_stop-1.png");
  EXPECT_EQ(result.files[1].file, "error_x_stop-1.png");
  for (const PlotFile& f : result.files) {
    EXPECT_TRUE(testing::HasPngSignature(dir.path() / f.file)) << f.file;
    EXPECT_GT(std::filesystem::file_size(dir.path() / f.file), 2000u) << f.file;
  }
  // The temporary folder is gone: only the PNGs remain.
  size_t entries = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir.path())) {
    ++entries;
    EXPECT_EQ(e.path().extension(), ".png") << e.path();
  }
  EXPECT_EQ(entries, result.files.size());
}

TEST(EvalPlotsTest, UndetectedTargetsAndOddIdsStillPlot) {
  if (FindExecutable("gnuplot").empty()) GTEST_SKIP() << "gnuplot is not installed: PNG check skipped";
  ScratchDir dir("plots_odd");
  std::vector<TruthFrame> truth = testing::MakeTruth(
      3, {{"it's a/sign", "stop", 1, 0, 0.75, 0.75, 30, 28, 0, 2},
          {"flat", "stop", 1, 5, 0.0, 0.75, 30, 28, 0, 2}});  // zero width: no normalized distance
  std::vector<PipelineReport> p;
  p.push_back({"a 'quoted' name", "x", Evaluate(truth, {}, EvalOptions{})});
  const PlotResult result = WritePlots(p, dir.path());
  ASSERT_EQ(result.files.size(), 6u);
  EXPECT_EQ(result.files[0].file, "confidence_it_s_a_sign.png");
  for (const PlotFile& f : result.files) EXPECT_TRUE(testing::HasPngSignature(dir.path() / f.file)) << f.file;
}

TEST(EvalPlotsTest, MissingGnuplotWritesNothing) {
  ScratchDir dir("no_gnuplot");
  PlotOptions options;
  options.gnuplot = (dir.path() / "no-such-gnuplot").string();
  const PlotResult result = WritePlots(TwoPipelines(), dir.path(), options);
  EXPECT_FALSE(result.gnuplot_found);
  EXPECT_TRUE(result.files.empty());
  EXPECT_TRUE(std::filesystem::is_empty(dir.path()));
}

TEST(EvalPlotsTest, FailingGnuplotIsAnErrorWithItsMessage) {
  ScratchDir dir("bad_gnuplot");
  const std::filesystem::path fake = dir.path() / "fake-gnuplot";
  {
    std::ofstream out(fake);
    out << "#!/bin/sh\necho 'plots.gp line 7: undefined variable: nonsense' >&2\nexit 1\n";
  }
  ::chmod(fake.c_str(), 0755);
  const std::filesystem::path out_dir = dir.path() / "out";
  std::filesystem::create_directories(out_dir);
  PlotOptions options;
  options.gnuplot = fake.string();
  try {
    WritePlots(TwoPipelines(), out_dir, options);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("exit status 1"));
    EXPECT_THAT(e.what(), HasSubstr("undefined variable"));
  }
  EXPECT_TRUE(std::filesystem::is_empty(out_dir));  // no half-written PNG, no temp folder
}

TEST(EvalPlotsTest, HungGnuplotIsKilled) {
  ScratchDir dir("hung_gnuplot");
  const std::filesystem::path fake = dir.path() / "fake-gnuplot";
  {
    std::ofstream out(fake);
    out << "#!/bin/sh\nexec sleep 30\n";
  }
  ::chmod(fake.c_str(), 0755);
  const std::filesystem::path out_dir = dir.path() / "out";
  std::filesystem::create_directories(out_dir);
  PlotOptions options;
  options.gnuplot = fake.string();
  options.timeout_s = 0.3;
  EXPECT_THROW(WritePlots(TwoPipelines(), out_dir, options), std::runtime_error);
}

TEST(EvalFindExecutableTest, PathLookup) {
  EXPECT_FALSE(FindExecutable("sh").empty());
  EXPECT_TRUE(FindExecutable("raven-no-such-program-xyz").empty());
  EXPECT_EQ(FindExecutable("/bin/sh"), "/bin/sh");
  EXPECT_TRUE(FindExecutable(RAVEN_SOURCE_DIR "/CMakeLists.txt").empty());  // not executable
}

}  // namespace
}  // namespace raven::eval
