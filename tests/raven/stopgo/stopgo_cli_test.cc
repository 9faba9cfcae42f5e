// `raven run --pipeline stopgo` (CONTRACT "Running") writes the same
// detections JSON lines as the RavenVision pipeline, and `raven eval`
// scores both side by side.
#include <fstream>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "../testing/run_command.h"
#include "../testing/temp_dir.h"
#include "raven/io/records.h"

namespace raven {
namespace {

using testing::CountLines;
using testing::RunRaven;
using testing::TempDir;

class StopGoCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    const testing::CommandResult r =
        RunRaven("simulate --scenario ideal --frames 6 --aa 1 --quiet --out " + *dir_ / "seq");
    ASSERT_EQ(r.exit_status, 0) << r.err;
  }
  static void TearDownTestSuite() { delete dir_; }
  static std::string Seq() { return *dir_ / "seq"; }
  static TempDir* dir_;
};
TempDir* StopGoCli::dir_ = nullptr;

TEST_F(StopGoCli, RunWritesOneDetectionsLinePerFrame) {
  TempDir out;
  const testing::CommandResult r =
      RunRaven("run --pipeline stopgo --quiet --timings --sequence " + Seq() + " --out " + out / "d.jsonl");
  ASSERT_EQ(r.exit_status, 0) << r.err;
  const std::vector<DetectionFrame> frames = ReadDetectionsFile(out / "d.jsonl");
  ASSERT_EQ(frames.size(), 6u);
  size_t objects = 0;
  for (size_t i = 0; i < frames.size(); ++i) {
    EXPECT_EQ(frames[i].frame, static_cast<int64_t>(i));
    EXPECT_GT(frames[i].latency_ms, 0.0);
    for (const Detection& d : frames[i].objects) {
      EXPECT_FALSE(d.label.has_value());
      EXPECT_GT(d.position_m[2], 0.0);
      EXPECT_GT(d.bbox.w, 0.0);
    }
    objects += frames[i].objects.size();
  }
  EXPECT_GT(objects, 0u);
  // Per-stage timings under the FramePipeline's names.
  std::ifstream in(out / "d.jsonl");
  std::string line;
  std::getline(in, line);
  const nlohmann::json j = nlohmann::json::parse(line);
  ASSERT_TRUE(j.contains("timings_ms"));
  EXPECT_TRUE(j["timings_ms"].contains("correspondence"));
}

TEST_F(StopGoCli, ColourClassifierAndTolerance) {
  TempDir out;
  const testing::CommandResult r =
      RunRaven("run --pipeline stopgo --stopgo-classifier colour --stopgo-tolerance --quiet --sequence " +
               Seq() + " --out " + out / "d.jsonl");
  ASSERT_EQ(r.exit_status, 0) << r.err;
  EXPECT_EQ(CountLines(testing::ReadWhole(out / "d.jsonl")), 6);
}

// Parse errors come before any input is read: any existing folder will do.
TEST(StopGoCliUsage, BadValuesAreUsageErrors) {
  const std::string dir = RAVEN_SOURCE_DIR;
  EXPECT_EQ(RunRaven("run --pipeline stopgoo --sequence " + dir).exit_status, 2);
  EXPECT_EQ(RunRaven("run --pipeline stopgo --stopgo-classifier half --sequence " + dir).exit_status, 2);
  const testing::CommandResult help = RunRaven("run --help");
  EXPECT_EQ(help.exit_status, 0);
  EXPECT_THAT(help.out, ::testing::HasSubstr("stopgo"));
  EXPECT_THAT(help.out, ::testing::HasSubstr("--stopgo-classifier"));
}

// Deliverable 5: both pipelines' detections of one drive in one report.
TEST_F(StopGoCli, EvalComparesStopGoWithRavenVision) {
  TempDir out;
  ASSERT_EQ(RunRaven("run --pipeline stopgo --quiet --sequence " + Seq() + " --out " + out / "stopgo.jsonl").exit_status, 0);
  ASSERT_EQ(RunRaven("run --quiet --sequence " + Seq() + " --out " + out / "raven.jsonl").exit_status, 0);
  const testing::CommandResult r =
      RunRaven("eval --truth " + Seq() + "/truth.jsonl --detections " + out / "stopgo.jsonl" +
               " --detections " + out / "raven.jsonl" + " --name stopgo --name raven --no-plots --out " +
               out / "report");
  ASSERT_EQ(r.exit_status, 0) << r.err;
  EXPECT_THAT(r.out, ::testing::HasSubstr("stopgo"));
  EXPECT_THAT(r.out, ::testing::HasSubstr("raven"));
  std::ifstream in(out / "report/metrics.json");
  const nlohmann::json m = nlohmann::json::parse(in);
  ASSERT_EQ(m["pipelines"].size(), 2u);
  EXPECT_EQ(m["pipelines"][0]["name"], "stopgo");
  EXPECT_EQ(m["pipelines"][1]["name"], "raven");
}

}  // namespace
}  // namespace raven
