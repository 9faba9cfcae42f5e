// `raven register` (CONTRACT "Registration"): the estimate for one pair as
// the last stdout line, errors as one line with exit status 1 or 2.
#include <cmath>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "../testing/run_command.h"
#include "../testing/temp_dir.h"
#include "raven/sim/scenario.h"
#include "raven/sim/simulate.h"

namespace raven {
namespace {

nlohmann::json LastJsonLine(const std::string& out) {
  const size_t end = out.find_last_not_of('\n');
  const size_t start = out.rfind('\n', end);
  return nlohmann::json::parse(out.substr(start == std::string::npos ? 0 : start + 1,
                                          end - (start == std::string::npos ? 0 : start + 1) + 1));
}

class RegisterCli : public ::testing::Test {
 protected:
  void SetUp() override {
    sim::SimulationOptions o = sim::ScenarioOptions("raven");
    o.left_misalignment.shift_px = -3.0;
    o.left_misalignment.roll_deg = 1.2;
    const auto frame = sim::RenderStereoFrame(o, 18);
    left_ = (dir_.path() / "l.png").string();
    right_ = (dir_.path() / "r.png").string();
    cv::imwrite(left_, frame.left);
    cv::imwrite(right_, frame.right);
  }
  raven::testing::TempDir dir_;
  std::string left_, right_;
};

TEST_F(RegisterCli, PrintsTheContractLine) {
  const auto r = raven::testing::RunRaven("register --left " + left_ + " --right " + right_);
  ASSERT_EQ(r.exit_status, 0) << r.err;
  const auto j = LastJsonLine(r.out);
  EXPECT_NEAR(j.at("shift_px").get<double>(), -3.0, 0.25);
  EXPECT_NEAR(j.at("roll_deg").get<double>(), 1.2, 0.15);
  EXPECT_GT(j.at("confidence").get<double>(), 0.3);
  EXPECT_LE(j.at("confidence").get<double>(), 1.0);
}

TEST_F(RegisterCli, VerboseAndThesisMethod) {
  const auto r = raven::testing::RunRaven("register --left " + left_ + " --right " + right_ +
                          " --method thesis --verbose");
  ASSERT_EQ(r.exit_status, 0) << r.err;
  EXPECT_NE(r.out.find("strip columns 0..52"), std::string::npos) << r.out;
  const auto j = LastJsonLine(r.out);
  EXPECT_NEAR(j.at("shift_px").get<double>(), -3.0, 1.0);  // the thesis's +-1 px
}

TEST_F(RegisterCli, TexturelessPairHasZeroConfidence) {
  const std::string flat = (dir_.path() / "flat.png").string();
  cv::imwrite(flat, cv::Mat(120, 160, CV_8UC3, cv::Scalar(120, 130, 140)));
  const auto r = raven::testing::RunRaven("register --left " + flat + " --right " + flat);
  ASSERT_EQ(r.exit_status, 0) << r.err;
  const auto j = LastJsonLine(r.out);
  EXPECT_EQ(j.at("confidence").get<double>(), 0.0);
  EXPECT_EQ(j.at("shift_px").get<double>(), 0.0);
}

TEST_F(RegisterCli, BadInputs) {
  auto r = raven::testing::RunRaven("register --left " + left_ + " --right /nonexistent.png");
  EXPECT_EQ(r.exit_status, 1);
  EXPECT_NE(r.err.find("/nonexistent.png"), std::string::npos) << r.err;
  const std::string small = (dir_.path() / "small.png").string();
  cv::imwrite(small, cv::Mat(60, 80, CV_8UC3, cv::Scalar(1, 2, 3)));
  r = raven::testing::RunRaven("register --left " + left_ + " --right " + small);
  EXPECT_EQ(r.exit_status, 1);
  EXPECT_NE(r.err.find("small.png"), std::string::npos) << r.err;
  const std::string junk = (dir_.path() / "junk.png").string();
  { std::FILE* f = std::fopen(junk.c_str(), "wb"); std::fputs("not a png", f); std::fclose(f); }
  r = raven::testing::RunRaven("register --left " + junk + " --right " + right_);
  EXPECT_EQ(r.exit_status, 1);
  EXPECT_NE(r.err.find("junk.png"), std::string::npos) << r.err;
  r = raven::testing::RunRaven("register --left " + left_);
  EXPECT_EQ(r.exit_status, 2);
  r = raven::testing::RunRaven("register --left " + left_ + " --right " + right_ + " --method magic");
  EXPECT_EQ(r.exit_status, 2);
}

}  // namespace
}  // namespace raven
