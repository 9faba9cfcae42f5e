// `raven demo` (apps/raven/cmd_demo.cc): simulate + run + eval into one
// folder, replacing only what a previous demo wrote there. Runs the built
// binary on a short drive (a few frames) so that the whole file stays fast.
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "../testing/run_command.h"
#include "raven/io/records.h"

namespace raven {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using testing::CountLines;
using testing::ReadWhole;
using testing::RunRaven;
using testing::TempDir;

void Touch(const fs::path& p, const std::string& text) { std::ofstream(p) << text; }

// The outputs a successful demo of `frames` frames leaves in out.
void ExpectDemoOutputs(const fs::path& out, int frames) {
  const std::vector<DetectionFrame> detections = ReadDetectionsFile((out / "detections.jsonl").string());
  ASSERT_EQ(detections.size(), static_cast<size_t>(frames));
  for (int i = 0; i < frames; ++i) EXPECT_EQ(detections[i].frame, i);
  EXPECT_EQ(CountLines(ReadWhole(out / "sequence" / "truth.jsonl")), frames);
  EXPECT_TRUE(fs::is_regular_file(out / "sequence" / "rig.yml"));
  ASSERT_TRUE(fs::is_regular_file(out / "annotated.mp4"));
  EXPECT_GT(fs::file_size(out / "annotated.mp4"), 0u);
  ASSERT_TRUE(fs::is_regular_file(out / "report" / "metrics.json"));
  const auto metrics = nlohmann::json::parse(ReadWhole(out / "report" / "metrics.json"));
  ASSERT_TRUE(metrics.contains("pipelines"));
  EXPECT_EQ(metrics["pipelines"].size(), 1u);
  EXPECT_THAT(ReadWhole(out / "report" / "report.html"), HasSubstr("<html"));
  const auto marker = nlohmann::json::parse(ReadWhole(out / "raven-demo.json"));
  EXPECT_EQ(marker["tool"], "raven demo");
  EXPECT_EQ(marker["complete"], true);
  EXPECT_EQ(marker["frames_processed"], frames);
  // Calibrated first (the default): the cross-hair set-up and the rig fitted to it.
  EXPECT_EQ(marker["calibration"], "crosshair");
  EXPECT_EQ(CountLines(ReadWhole(out / "calibration" / "truth.jsonl")), 60);
  ASSERT_TRUE(fs::is_regular_file(out / "calibrated-rig.yml"));
  EXPECT_THAT(ReadWhole(out / "calibrated-rig.yml"), HasSubstr("alpha_poly"));
  EXPECT_EQ(marker["calibration_errors"]["targets"], 60);
  EXPECT_LT(marker["calibration_errors"]["after"]["z"].get<double>(),
            0.2 * marker["calibration_errors"]["before"]["z"].get<double>());
}

double OverallMedianZError(const fs::path& out) {
  const auto metrics = nlohmann::json::parse(ReadWhole(out / "report" / "metrics.json"));
  return metrics["pipelines"][0]["overall"]["errors"]["z"]["median_abs"].get<double>();
}

TEST(DemoCli, HelpTeachesWhatItDoesAndWrites) {
  const auto r = RunRaven("demo --help");
  EXPECT_EQ(r.exit_status, 0);
  for (const char* word : {"--out", "--frames", "--scenario", "--force", "--quiet", "out/demo", "simulate",
                           "--calibration", "calibrated-rig.yml", "cross-hair",
                           "detections.jsonl", "annotated.mp4", "metrics.json", "report.html", "latency"})
    EXPECT_THAT(r.out, HasSubstr(word)) << word;
}

TEST(DemoCli, SmallRunWritesEverythingAndASecondRunReplacesIt) {
  TempDir tmp;
  const fs::path out = tmp.path() / "demo";  // does not exist yet: created
  auto r = RunRaven("demo --quiet --frames 6 --out '" + out.string() + "'");
  ASSERT_EQ(r.exit_status, 0) << r.err;
  ExpectDemoOutputs(out, 6);
  // stdout: the eval table and one line with the latency and the paths.
  EXPECT_THAT(r.out, HasSubstr("overall"));
  EXPECT_THAT(r.out, HasSubstr("median"));
  EXPECT_THAT(r.out, HasSubstr("p95"));
  EXPECT_THAT(r.out, HasSubstr((out / "report").string()));
  EXPECT_THAT(r.out, HasSubstr("rig calibrated on 60 cross-hair targets"));
  EXPECT_THAT(r.err, ::testing::Not(HasSubstr("[1/5]"))) << "--quiet must silence the progress";

  // Leftovers of the previous run inside the demo's own outputs go; what
  // someone else put in OUT stays.
  Touch(out / "report" / "stale.png", "old");
  Touch(out / "notes.txt", "mine");
  r = RunRaven("demo --frames 4 --out '" + out.string() + "'");
  ASSERT_EQ(r.exit_status, 0) << r.err;
  ExpectDemoOutputs(out, 4);
  EXPECT_FALSE(fs::exists(out / "report" / "stale.png"));
  EXPECT_EQ(ReadWhole(out / "notes.txt"), "mine");
  for (const char* stage : {"[1/5] calibrate", "[2/5] simulate", "[3/5] run", "[4/5] eval", "[5/5] report"})
    EXPECT_THAT(r.err, HasSubstr(stage)) << stage;
}

// The drive ranged with the calibrated rig against the nominal one (rated
// view angles, no distortion correction): the thesis's 4.5 remedy. And
// --calibration none leaves no calibration of an earlier demo behind.
TEST(DemoCli, CalibratedRigRangesBetterThanTheNominalOne) {
  TempDir tmp;
  const fs::path calibrated = tmp.path() / "calibrated", nominal = tmp.path() / "nominal";
  auto r = RunRaven("demo --quiet --frames 12 --out '" + calibrated.string() + "'");
  ASSERT_EQ(r.exit_status, 0) << r.err;
  r = RunRaven("demo --quiet --frames 12 --out '" + nominal.string() + "'");
  ASSERT_EQ(r.exit_status, 0) << r.err;
  ASSERT_TRUE(fs::exists(nominal / "calibrated-rig.yml"));
  r = RunRaven("demo --frames 12 --calibration none --out '" + nominal.string() + "'");
  ASSERT_EQ(r.exit_status, 0) << r.err;
  EXPECT_THAT(r.err, HasSubstr("[1/4] simulate"));
  EXPECT_THAT(r.err, HasSubstr("the nominal rig"));
  EXPECT_THAT(r.out, ::testing::Not(HasSubstr("rig calibrated")));
  EXPECT_FALSE(fs::exists(nominal / "calibrated-rig.yml"));
  EXPECT_FALSE(fs::exists(nominal / "calibration"));
  EXPECT_EQ(nlohmann::json::parse(ReadWhole(nominal / "raven-demo.json"))["calibration"], "none");
  const double z_calibrated = OverallMedianZError(calibrated), z_nominal = OverallMedianZError(nominal);
  EXPECT_LT(z_calibrated, 0.7 * z_nominal) << z_calibrated << " vs " << z_nominal;
}

TEST(DemoCli, RefusesAnUnrelatedFolderUnlessForced) {
  TempDir tmp;
  Touch(tmp.path() / "keep.txt", "mine");
  auto r = RunRaven("demo --quiet --frames 2 --out '" + tmp.path().string() + "'");
  EXPECT_EQ(r.exit_status, 1);
  EXPECT_EQ(CountLines(r.err), 1) << r.err;
  EXPECT_THAT(r.err, HasSubstr(tmp.path().string()));
  EXPECT_THAT(r.err, HasSubstr("--force"));
  EXPECT_EQ(ReadWhole(tmp.path() / "keep.txt"), "mine");
  EXPECT_FALSE(fs::exists(tmp.path() / "sequence"));
  EXPECT_FALSE(fs::exists(tmp.path() / "raven-demo.json"));

  r = RunRaven("demo --quiet --force --frames 2 --out '" + tmp.path().string() + "'");
  ASSERT_EQ(r.exit_status, 0) << r.err;
  ExpectDemoOutputs(tmp.path(), 2);
  EXPECT_EQ(ReadWhole(tmp.path() / "keep.txt"), "mine");
}

TEST(DemoCli, OutThatIsAFileFailsInOneLine) {
  TempDir tmp;
  Touch(tmp.path() / "file", "x");
  const auto r = RunRaven("demo --quiet --frames 2 --out '" + (tmp.path() / "file").string() + "'");
  EXPECT_EQ(r.exit_status, 1);
  EXPECT_EQ(CountLines(r.err), 1) << r.err;
  EXPECT_THAT(r.err, HasSubstr("not a folder"));
}

TEST(DemoCli, BadFlagValuesAreUsageErrors) {
  TempDir tmp;
  const std::string out = " --out '" + (tmp.path() / "demo").string() + "'";
  for (const std::string args :
       {"--frames 0", "--scenario nowhere", "--scenario crosshair --frames 6", "--calibration chessboard"}) {
    const auto r = RunRaven("demo --quiet " + args + out);
    EXPECT_EQ(r.exit_status, 2) << args;
    EXPECT_EQ(CountLines(r.err), 1) << args << ": " << r.err;
  }
  EXPECT_FALSE(fs::exists(tmp.path() / "demo")) << "a usage error must write nothing";
}

}  // namespace
}  // namespace raven
