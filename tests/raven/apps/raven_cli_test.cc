// The CLI contract (CONTRACT.md "Build and binary"): git-style subcommands,
// --help everywhere, exit 0 / 2 (usage) / 1 (failure, one line on stderr).
#include <filesystem>
#include <fstream>

#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <gtest/gtest.h>

#include "../testing/run_command.h"

namespace raven {
namespace {

using ::testing::HasSubstr;
using testing::CountLines;
using testing::RunRaven;

TEST(RavenCli, HelpListsTheSubcommands) {
  const auto r = RunRaven("--help");
  EXPECT_EQ(r.exit_status, 0);
  EXPECT_THAT(r.out, HasSubstr("simulate"));
  EXPECT_THAT(r.out, HasSubstr("eval"));
  EXPECT_THAT(r.out, HasSubstr("right camera"));
}

TEST(RavenCli, EverySubcommandHasHelp) {
  for (const char* sub : {"run", "simulate", "eval"}) {
    const auto r = RunRaven(std::string(sub) + " --help");
    EXPECT_EQ(r.exit_status, 0) << sub;
    EXPECT_THAT(r.out, HasSubstr("--out")) << sub;
  }
}

TEST(RavenCli, NoSubcommandIsAUsageError) {
  const auto r = RunRaven("");
  EXPECT_EQ(r.exit_status, 2);
  EXPECT_EQ(CountLines(r.err), 1) << r.err;
}

TEST(RavenCli, UnknownSubcommandOrFlagIsAUsageError) {
  auto r = RunRaven("frobnicate");
  EXPECT_EQ(r.exit_status, 2);
  EXPECT_EQ(CountLines(r.err), 1) << r.err;
  r = RunRaven("simulate --no-such-flag");
  EXPECT_EQ(r.exit_status, 2);
  EXPECT_EQ(CountLines(r.err), 1) << r.err;
}

TEST(RavenCli, RunNeedsAnInput) {
  const auto r = RunRaven("run --out /dev/null");
  EXPECT_EQ(r.exit_status, 2);
  EXPECT_EQ(CountLines(r.err), 1) << r.err;
  EXPECT_EQ(RunRaven("run --sequence /no/such/folder").exit_status, 2);
  EXPECT_EQ(RunRaven("run --left a").exit_status, 2);  // --right and --rig needed too
}

TEST(RavenCli, RunOnABadRigNamesTheFileAndField) {
  testing::TempDir dir;
  std::filesystem::create_directories(dir.path() / "seq/left");
  std::filesystem::create_directories(dir.path() / "seq/right");
  {
    std::ofstream rig(dir / "seq/rig.yml");
    rig << "%YAML:1.0\nimage_width: 160\nimage_height: 120\nbaseline_m: -0.5\n"
           "hfov_deg: 57.\nvfov_deg: 41.\n";
  }
  const auto r = RunRaven("run --sequence " + (dir / "seq"));
  EXPECT_EQ(r.exit_status, 1);
  EXPECT_EQ(CountLines(r.err), 1) << r.err;
  EXPECT_THAT(r.err, HasSubstr("rig.yml"));
  EXPECT_THAT(r.err, HasSubstr("baseline_m"));
}

TEST(RavenCli, RunWritesOneLinePerFrame) {
  testing::TempDir dir;
  ASSERT_EQ(RunRaven("simulate --scenario raven --frames 3 --quiet --out " + (dir / "seq")).exit_status, 0);
  const auto r = RunRaven("run --quiet --sequence " + (dir / "seq") + " --out " + (dir / "det.jsonl"));
  EXPECT_EQ(r.exit_status, 0) << r.err;
  EXPECT_EQ(CountLines(testing::ReadWhole(dir.path() / "det.jsonl")), 3);
}

// The second colour fits (--second-fit-px), the interior test
// (--interior-test), the face boxes (--hybrid-extension), the faint fits
// (--faint-fit), the compactness test (--fit-min-fill), the low-contrast
// windows (--low-contrast-windows) and the
// world limit over the road (--max-height-m) are wired to the pipeline:
// turning each off changes what three frames of the raven drive give; bad
// values are usage errors.
TEST(RavenCli, RunWindowFitAndWindowTestSwitches) {
  testing::TempDir dir;
  ASSERT_EQ(RunRaven("simulate --scenario raven --frames 3 --quiet --out " + (dir / "seq")).exit_status, 0);
  const auto objects = [&](const std::string& flags) {
    const std::string out = dir / "det.jsonl";
    const auto r = RunRaven("run --quiet --sequence " + (dir / "seq") + " --out " + out + " " + flags);
    EXPECT_EQ(r.exit_status, 0) << flags << ": " << r.err;
    // Per frame, what was found (not the latency, which varies).
    std::vector<std::string> frames;
    std::istringstream lines(testing::ReadWhole(out));
    for (std::string line; std::getline(lines, line);)
      frames.push_back(nlohmann::json::parse(line)["objects"].dump());
    return frames;
  };
  const std::vector<std::string> defaults = objects("");
  ASSERT_EQ(defaults.size(), 3u);
  EXPECT_NE(objects("--second-fit-px 0"), defaults);
  // The interior test's rejections on these frames are windows on nothing
  // conspicuous or high over the road, which the defaults drop before it.
  EXPECT_NE(objects("--low-contrast-windows keep --max-height-m 0 --interior-test off"),
            objects("--low-contrast-windows keep --max-height-m 0"));
  EXPECT_NE(objects("--hybrid-extension -1"), defaults);
  EXPECT_NE(objects("--faint-fit 0"), defaults);
  EXPECT_NE(objects("--low-contrast-windows keep"), defaults);
  EXPECT_NE(objects("--max-height-m 0"), defaults);
  EXPECT_NE(objects("--patch-check 0"), defaults);
  EXPECT_NE(objects("--fit-min-fill 0.9"), defaults);
  EXPECT_NE(objects("--fit-min-fill 0.9 --fit-min-fill-box 100000"), objects("--fit-min-fill 0.9"));
  EXPECT_EQ(objects("--second-fit-px 4 --interior-test on --hybrid-extension 0.25 --faint-fit 0.6 "
                    "--low-contrast-windows drop --patch-check 0.85 --fit-min-fill 0.4 --fit-min-fill-box 30"),
            defaults);
  EXPECT_EQ(RunRaven("run --quiet --sequence " + (dir / "seq") + " --interior-test maybe").exit_status, 2);
  EXPECT_EQ(RunRaven("run --quiet --sequence " + (dir / "seq") + " --second-fit-px -1").exit_status, 2);
  EXPECT_EQ(RunRaven("run --quiet --sequence " + (dir / "seq") + " --hybrid-extension 20").exit_status, 2);
  EXPECT_EQ(RunRaven("run --quiet --sequence " + (dir / "seq") + " --faint-fit 1").exit_status, 2);
  EXPECT_EQ(RunRaven("run --quiet --sequence " + (dir / "seq") + " --low-contrast-windows maybe").exit_status, 2);
  EXPECT_EQ(RunRaven("run --quiet --sequence " + (dir / "seq") + " --max-height-m -1").exit_status, 2);
  EXPECT_EQ(RunRaven("run --quiet --sequence " + (dir / "seq") + " --patch-check -1").exit_status, 2);
  EXPECT_EQ(RunRaven("run --quiet --sequence " + (dir / "seq") + " --fit-min-fill 2").exit_status, 2);
  EXPECT_EQ(RunRaven("run --quiet --sequence " + (dir / "seq") + " --fit-min-fill-box 0").exit_status, 2);
}

// CONTRACT: OpenCV stereo_calib's intrinsics.yml + extrinsics.yml, given
// together, are accepted in place of rig.yml.
TEST(RavenCli, RunAcceptsOpenCvStereoCalibFiles) {
  testing::TempDir dir;
  ASSERT_EQ(RunRaven("simulate --scenario ideal --frames 2 --quiet --out " + (dir / "seq")).exit_status, 0);
  const double f = 80.0 / std::tan(28.5 * CV_PI / 180.0);
  const cv::Mat M = (cv::Mat_<double>(3, 3) << f, 0, 79.5, 0, f, 59.5, 0, 0, 1);
  const cv::Mat D = cv::Mat::zeros(1, 5, CV_64F);
  {
    cv::FileStorage fs(dir / "intrinsics.yml", cv::FileStorage::WRITE);
    fs << "M1" << M << "D1" << D << "M2" << M << "D2" << D;
  }
  {
    cv::FileStorage fs(dir / "extrinsics.yml", cv::FileStorage::WRITE);
    fs << "R" << cv::Mat(cv::Mat::eye(3, 3, CV_64F)) << "T" << cv::Mat((cv::Mat_<double>(3, 1) << -0.5, 0, 0));
  }
  const auto r = RunRaven("run --quiet --left " + (dir / "seq/left") + " --right " + (dir / "seq/right") +
                          " --rig " + (dir / "intrinsics.yml") + " --rig " + (dir / "extrinsics.yml") +
                          " --out " + (dir / "det.jsonl"));
  EXPECT_EQ(r.exit_status, 0) << r.err;
  EXPECT_EQ(CountLines(testing::ReadWhole(dir.path() / "det.jsonl")), 2);
}

TEST(RavenCli, VersionFlag) {
  const auto r = RunRaven("--version");
  EXPECT_EQ(r.exit_status, 0);
  EXPECT_THAT(r.out, HasSubstr("raven"));
}

}  // namespace
}  // namespace raven
