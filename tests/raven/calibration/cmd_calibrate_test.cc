// `raven calibrate` as a program: the CONTRACT's last-line JSON, the rig it
// writes, exit statuses (2 usage, 1 one line naming the file or field).
#include <filesystem>
#include <fstream>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "../testing/run_command.h"
#include "raven/io/rig_file.h"

namespace raven {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using testing::CountLines;
using testing::RunRaven;

std::string LastLine(const std::string& out) {
  std::string s = out;
  while (!s.empty() && s.back() == '\n') s.pop_back();
  const size_t at = s.rfind('\n');
  return at == std::string::npos ? s : s.substr(at + 1);
}

// One simulated cross-hair sequence for the whole suite.
class CalibrateCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new testing::TempDir();
    // Under the sanitizers the (instrumented) simulator renders 1 x 1
    // samples per pixel instead of 3 x 3; the goals hold there too.
#if defined(__SANITIZE_ADDRESS__)
    const std::string aa = " --aa 1";
#else
    const std::string aa;
#endif
    const testing::CommandResult r =
        RunRaven("simulate --scenario crosshair --quiet" + aa + " --out " + Sequence());
    ASSERT_EQ(r.exit_status, 0) << r.err;
  }
  static void TearDownTestSuite() { delete dir_; }
  static std::string Sequence() { return *dir_ / "crosshair"; }
  static testing::TempDir* dir_;
  testing::TempDir scratch_;
};

testing::TempDir* CalibrateCli::dir_ = nullptr;

TEST_F(CalibrateCli, CrosshairPrintsTheContractSummaryAndWritesTheRig) {
  const std::string rig = scratch_ / "rig.yml";
  const testing::CommandResult r =
      RunRaven("calibrate crosshair --sequence " + Sequence() + " --out " + rig);
  ASSERT_EQ(r.exit_status, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(LastLine(r.out));
  EXPECT_EQ(j["targets"], 60);
  for (const char* k : {"x", "y", "z"}) {
    EXPECT_LE(j["after"][k].get<double>(), 0.01) << k;  // the <= 1 % goal
    EXPECT_GE(j["before"][k].get<double>(), 0.0) << k;
  }
  EXPECT_GT(j["before"]["z"].get<double>(), j["after"]["z"].get<double>());
  const Rig written = ReadRigFile(rig);
  EXPECT_TRUE(written.alpha_model && written.beta_model);  // CONTRACT keys
  EXPECT_TRUE(written.alpha_poly && written.beta_poly);    // the default --model poly
  EXPECT_NEAR(written.hfov_deg, 55.0, 1.0);                // eq. 4-1's effective alpha_max
  EXPECT_THAT(r.out, HasSubstr("effective view angles (eq. 4-1)"));
  // Written atomically: nothing but the rig in the folder.
  int files = 0;
  for (const auto& entry : fs::directory_iterator(scratch_.path())) {
    (void)entry;
    ++files;
  }
  EXPECT_EQ(files, 1);
}

TEST_F(CalibrateCli, CrosshairLinearModelAndSamples) {
  const std::string rig = scratch_ / "rig.yml", csv = scratch_ / "targets.csv";
  const testing::CommandResult r = RunRaven("calibrate crosshair --sequence " + Sequence() +
                                            " --model linear --samples " + csv + " --out " + rig);
  ASSERT_EQ(r.exit_status, 0) << r.err;
  const Rig written = ReadRigFile(rig);
  EXPECT_FALSE(written.alpha_poly.has_value());
  EXPECT_EQ(CountLines(testing::ReadWhole(csv)), 61);  // header + 60 targets
}

TEST_F(CalibrateCli, ReportPrintsTableFourOne) {
  const std::string json = scratch_ / "report.json";
  const testing::CommandResult r =
      RunRaven("calibrate report --no-loo --sequence " + Sequence() + " --json " + json);
  ASSERT_EQ(r.exit_status, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("| Polynomial alpha(u, v), beta(u, v), degree 3 (4.5.1) |"));
  EXPECT_THAT(r.out, HasSubstr("| Thesis: after (first-order models) |"));
  EXPECT_EQ(nlohmann::json::parse(testing::ReadWhole(json))["targets"], 60);
}

TEST_F(CalibrateCli, MissingTruthIsOneLineNamingTheFile) {
  const fs::path copy = scratch_.path() / "seq";
  fs::copy(Sequence(), copy, fs::copy_options::recursive);
  fs::remove(copy / "truth.jsonl");
  const testing::CommandResult r = RunRaven("calibrate crosshair --sequence " + copy.string() +
                                            " --out " + (scratch_ / "rig.yml"));
  EXPECT_EQ(r.exit_status, 1);
  EXPECT_EQ(CountLines(r.err), 1) << r.err;
  EXPECT_THAT(r.err, HasSubstr("truth.jsonl"));
  EXPECT_FALSE(fs::exists(scratch_ / "rig.yml"));
}

TEST_F(CalibrateCli, BadRigInTheSequenceNamesTheField) {
  const fs::path copy = scratch_.path() / "seq";
  fs::copy(Sequence(), copy, fs::copy_options::recursive);
  std::ofstream(copy / "rig.yml") << "%YAML:1.0\nimage_width: 160\nimage_height: 120\n";
  const testing::CommandResult r = RunRaven("calibrate crosshair --sequence " + copy.string() +
                                            " --out " + (scratch_ / "rig.yml"));
  EXPECT_EQ(r.exit_status, 1);
  EXPECT_EQ(CountLines(r.err), 1) << r.err;
  EXPECT_THAT(r.err, HasSubstr("rig.yml: baseline_m: missing"));
}

TEST(CalibrateCliUsage, BadUsageExitsTwo) {
  testing::TempDir dir;
  for (const std::string& args :
       {std::string("calibrate"), std::string("calibrate crosshair --out x.yml"),
        "calibrate crosshair --sequence " + dir.path().string(),
        "calibrate crosshair --sequence " + dir.path().string() + " --out r.yml --model cubic",
        "calibrate chessboard --images " + dir.path().string() + " --board 9x9 --out r.yml",
        "calibrate chessboard --images " + dir.path().string() + " --board nine --out r.yml",
        "calibrate chessboard --images " + dir.path().string() + " --board 9x6 --out r.yml "
        "--outlier-factor 0.5",
        "calibrate report --sequence " + dir.path().string() + " --unknown",
        "calibrate render-chessboard --out " + dir.path().string() + " --pairs 0"}) {
    const testing::CommandResult r = RunRaven(args);
    EXPECT_EQ(r.exit_status, 2) << args << "\n" << r.err;
    EXPECT_EQ(CountLines(r.err), 1) << args << "\n" << r.err;
  }
}

TEST(CalibrateCliUsage, HelpTeaches) {
  const testing::CommandResult r = RunRaven("calibrate crosshair --help");
  EXPECT_EQ(r.exit_status, 0);
  for (const char* word : {"--sequence", "--model", "poly", "eq. 4-1", "truth.jsonl", "--degree"})
    EXPECT_THAT(r.out, HasSubstr(word));
  const testing::CommandResult c = RunRaven("calibrate chessboard --help");
  for (const char* word : {"--board", "--square-m", "epipolar_px", "rational"})
    EXPECT_THAT(c.out, HasSubstr(word));
}

TEST(CalibrateCliChessboard, OpenCvSamplePairs) {
  const std::string samples = std::string(RAVEN_SOURCE_DIR) + "/data/opencv-samples";
  if (!fs::exists(fs::path(samples) / "left01.jpg"))
    GTEST_SKIP() << "OpenCV chessboard samples not in " << samples << " (run scripts/fetch_samples.sh)";
  testing::TempDir dir;
  const std::string rig = dir / "rig.yml";
  const testing::CommandResult r =
      RunRaven("calibrate chessboard --images " + samples + " --board 9x6 --out " + rig);
  ASSERT_EQ(r.exit_status, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(LastLine(r.out));
  EXPECT_GE(j["pairs_used"].get<int>(), 12);
  EXPECT_LT(j["rms_px"].get<double>(), 0.634);
  EXPECT_LT(j["epipolar_px"].get<double>(), 0.445);
  EXPECT_TRUE(ReadRigFile(rig).calibration.has_value());
  // An empty folder: one line naming it, exit 1.
  testing::TempDir empty;
  const testing::CommandResult e = RunRaven("calibrate chessboard --images " +
                                            empty.path().string() + " --board 9x6 --out " + rig);
  EXPECT_EQ(e.exit_status, 1);
  EXPECT_EQ(CountLines(e.err), 1) << e.err;
  EXPECT_THAT(e.err, HasSubstr(empty.path().string()));
}

}  // namespace
}  // namespace raven
