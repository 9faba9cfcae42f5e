// `raven disparity` end to end (CONTRACT: PFM, left reference, inf unknown;
// exit 0/1/2 with one line on stderr), on a synthetic pair of known
// disparity written to PNG files.
#include <cmath>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "../testing/run_command.h"
#include "../testing/temp_dir.h"
#include "raven/core/rig.h"
#include "raven/dense/pfm.h"
#include "raven/io/rig_file.h"
#include "synthetic_stereo.h"

namespace raven::dense {
namespace {

using raven::testing::RunRaven;
using raven::testing::TempDir;

nlohmann::json LastJsonLine(const std::string& out) {
  std::string line, last;
  std::istringstream in(out);
  while (std::getline(in, line))
    if (!line.empty()) last = line;
  return nlohmann::json::parse(last);
}

class DisparityCli : public ::testing::Test {
 protected:
  void SetUp() override {
    const testing::SyntheticPair p = testing::MakePlanes(160, 90, 7.5, 21.0, cv::Rect(60, 20, 50, 40), 21);
    pair_ = p;
    left_ = dir_ / "left.png";
    right_ = dir_ / "right.png";
    cv::imwrite(left_, p.left);
    cv::imwrite(right_, p.right);
    cv::Mat truth16;
    p.truth.convertTo(truth16, CV_16U, 4.0);  // disparity * 4, as a 16-bit PNG
    cv::imwrite(dir_ / "truth.png", truth16);
  }
  std::string Base() const { return "disparity --left " + left_ + " --right " + right_ + " --max-disparity 31"; }
  TempDir dir_;
  std::string left_, right_;
  testing::SyntheticPair pair_;
};

TEST_F(DisparityCli, HelpTeachesEveryFlag) {
  const auto r = RunRaven("disparity --help");
  EXPECT_EQ(r.exit_status, 0);
  for (const char* flag : {"--left", "--right", "--max-disparity", "--out", "--png", "--rig", "--depth", "--ply",
                           "--paths", "--threads", "--census", "--p1", "--p2", "--subpixel", "--uniqueness",
                           "--lr-tolerance", "--speckle-size", "--hole-fill", "--levels", "--truth", "PFM",
                           "LEFT-reference", "+inf"})
    EXPECT_NE(r.out.find(flag), std::string::npos) << flag;
}

TEST_F(DisparityCli, WritesPfmPngAndScoresAgainstTruth) {
  const std::string out = dir_ / "d.pfm", png = dir_ / "d.png";
  const auto r = RunRaven(Base() + " --out " + out + " --png " + png + " --threads 2 --truth " + (dir_ / "truth.png") +
                          " --truth-scale 4 --bad-threshold 1");
  ASSERT_EQ(r.exit_status, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;
  const cv::Mat d = ReadPfm(out);
  ASSERT_EQ(d.size(), cv::Size(160, 90));
  EXPECT_NEAR(d.at<float>(10, 100), 7.5f, 0.5f);  // background
  EXPECT_NEAR(d.at<float>(40, 85), 21.0f, 0.5f);  // foreground
  const cv::Mat colour = cv::imread(png, cv::IMREAD_UNCHANGED);
  EXPECT_EQ(colour.type(), CV_8UC3);
  const nlohmann::json j = LastJsonLine(r.out);
  EXPECT_EQ(j["width"], 160);
  EXPECT_LT(j["truth"]["bad"].get<double>(), 0.1);
  EXPECT_DOUBLE_EQ(j["truth"]["coverage"].get<double>(), 1.0);
  // No temporary files left behind.
  for (const auto& e : std::filesystem::directory_iterator(dir_.path()))
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
}

TEST_F(DisparityCli, UnknownIsInfWithoutHoleFilling) {
  const std::string out = dir_ / "d.pfm";
  const auto r = RunRaven(Base() + " --out " + out + " --hole-fill none --quiet");
  ASSERT_EQ(r.exit_status, 0) << r.err;
  EXPECT_EQ(raven::testing::CountLines(r.out), 1);  // --quiet: the JSON line only
  const cv::Mat d = ReadPfm(out);
  int inf = 0;
  for (int y = 0; y < d.rows; ++y)
    for (int x = 0; x < d.cols; ++x) inf += std::isinf(d.at<float>(y, x)) && d.at<float>(y, x) > 0;
  EXPECT_GT(inf, 100);  // at least the left border and the occlusion left of the foreground
}

TEST_F(DisparityCli, DepthAndPointCloudWithARig) {
  Rig rig;
  rig.image_width = 320;  // twice these images: the focal length scales by 1/2
  rig.image_height = 180;
  rig.hfov_deg = 90.0;
  rig.baseline_m = 0.3;
  WriteRigFile(dir_ / "rig.yml", rig);
  const std::string depth = dir_ / "z.pfm", ply = dir_ / "c.ply";
  const auto r = RunRaven(Base() + " --out " + (dir_ / "d.pfm") + " --rig " + (dir_ / "rig.yml") + " --depth " +
                          depth + " --ply " + ply);
  ASSERT_EQ(r.exit_status, 0) << r.err;
  const nlohmann::json j = LastJsonLine(r.out);
  EXPECT_NEAR(j["focal_px"].get<double>(), 80.0, 1e-9);  // (160 / 2) / tan(45 deg)
  const cv::Mat d = ReadPfm(dir_ / "d.pfm"), z = ReadPfm(depth);
  EXPECT_NEAR(z.at<float>(10, 100), 80.0 * 0.3 / d.at<float>(10, 100), 1e-4);
  std::ifstream in(ply, std::ios::binary);
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header, "ply");
  std::string contents((std::istreambuf_iterator<char>(in)), {});
  EXPECT_NE(contents.find("element vertex " + std::to_string(j["points"].get<int>())), std::string::npos);
  EXPECT_GT(j["points"].get<int>(), 160 * 90 / 2);
}

TEST_F(DisparityCli, UsageErrorsExitTwo) {
  const std::string out = " --out " + (dir_ / "d.pfm");
  for (const std::string& args :
       {"disparity --left " + left_ + " --right " + right_ + out,  // no --max-disparity
        Base() + out + " --paths 5", Base() + out + " --depth " + (dir_ / "z.pfm"),  // --depth needs --rig
        Base() + out + " --census 8x7", Base() + out + " --census 11x7", Base() + out + " --p1 50 --p2 40",
        Base() + out + " --subpixel cubic", Base() + " --out " + (dir_ / "d.pfm") + " --left " + (dir_ / "none.png")}) {
    const auto r = RunRaven(args);
    EXPECT_EQ(r.exit_status, 2) << args << "\n" << r.err;
    EXPECT_EQ(raven::testing::CountLines(r.err), 1) << args << "\n" << r.err;
  }
}

TEST_F(DisparityCli, BadInputExitsOneNamingTheFile) {
  const std::string junk = dir_ / "junk.png";
  std::ofstream(junk) << "not an image";
  auto r = RunRaven("disparity --left " + junk + " --right " + right_ + " --max-disparity 15 --out " + (dir_ / "d.pfm"));
  EXPECT_EQ(r.exit_status, 1);
  EXPECT_NE(r.err.find("junk.png"), std::string::npos) << r.err;
  EXPECT_EQ(raven::testing::CountLines(r.err), 1);
  cv::Mat small(20, 30, CV_8UC1, cv::Scalar(9));
  const std::string small_path = dir_ / "small.png";
  cv::imwrite(small_path, small);
  r = RunRaven("disparity --left " + left_ + " --right " + small_path + " --max-disparity 15 --out " + (dir_ / "d.pfm"));
  EXPECT_EQ(r.exit_status, 1);
  EXPECT_NE(r.err.find("small.png"), std::string::npos) << r.err;
  r = RunRaven(Base() + " --out " + (dir_ / "no-such-dir/d.pfm"));
  EXPECT_EQ(r.exit_status, 1);
  EXPECT_NE(r.err.find("d.pfm"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace raven::dense
