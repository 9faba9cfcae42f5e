#include "raven/io/rig_file.h"

#include <fstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/persistence.hpp>

#include "../testing/temp_dir.h"

namespace raven {
namespace {

using ::testing::HasSubstr;

OpenCvCalibration Calibration() {
  OpenCvCalibration c;
  c.M1 = (cv::Mat_<double>(3, 3) << 150, 0, 80, 0, 151, 60, 0, 0, 1);
  c.M2 = (cv::Mat_<double>(3, 3) << 149, 0, 79, 0, 150, 61, 0, 0, 1);
  c.D1 = (cv::Mat_<double>(1, 5) << -0.2, 0.05, 0, 0, 0);
  c.D2 = (cv::Mat_<double>(1, 5) << -0.18, 0.04, 0, 0, 0);
  cv::Rodrigues(cv::Vec3d(0.001, 0.01, -0.002), c.R);
  c.T = (cv::Mat_<double>(3, 1) << -0.5, 0.002, 0.001);
  return c;
}

TEST(RigFile, RoundTripsEveryField) {
  testing::TempDir dir;
  Rig rig;
  rig.image_width = 640;
  rig.image_height = 480;
  rig.baseline_m = 0.31;
  rig.hfov_deg = 55.5;
  rig.vfov_deg = 42.25;
  rig.camera_height_m = 1.5;
  rig.alpha_model = LinearAngleModel{0.34, -27.4};
  rig.beta_model = LinearAngleModel{-0.61, 36.8};
  rig.calibration = Calibration();
  const std::string path = dir / "rig.yml";
  WriteRigFile(path, rig);

  std::ifstream in(path);
  std::string first_line;
  std::getline(in, first_line);
  EXPECT_EQ(first_line, "%YAML:1.0");  // CONTRACT: cv::FileStorage YAML

  const Rig back = ReadRigFile(path);
  EXPECT_EQ(back.image_width, 640);
  EXPECT_EQ(back.image_height, 480);
  EXPECT_DOUBLE_EQ(back.baseline_m, 0.31);
  EXPECT_DOUBLE_EQ(back.hfov_deg, 55.5);
  EXPECT_DOUBLE_EQ(back.vfov_deg, 42.25);
  EXPECT_DOUBLE_EQ(*back.camera_height_m, 1.5);
  EXPECT_DOUBLE_EQ(back.alpha_model->slope_deg_per_px, 0.34);
  EXPECT_DOUBLE_EQ(back.beta_model->intercept_deg, 36.8);
  ASSERT_TRUE(back.calibration.has_value());
  EXPECT_EQ(cv::norm(back.calibration->R, rig.calibration->R, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(back.calibration->D1, rig.calibration->D1, cv::NORM_INF), 0.0);
}

TEST(RigFile, RoundTripsTheModelExtensions) {
  testing::TempDir dir;
  Rig rig;
  rig.alpha_model = LinearAngleModel{0.35, -28.0};
  rig.beta_model = LinearAngleModel{-0.33, 19.8};
  cv::Mat a = (cv::Mat_<double>(4, 2) << 0.01, 0.02, 27.5, 0.0, 0.0, 0.3, 1.1, 0.0);
  cv::Mat b = (cv::Mat_<double>(2, 4) << 0.0, -19.6, 0.0, -0.7, 0.0, 0.01, 0.0, 0.0);
  rig.alpha_poly = PolynomialAngleModel{a};
  rig.beta_poly = PolynomialAngleModel{b};
  rig.range_models = {RangeBandModel{0, 35.5, {0.351, -28.1}, {-0.331, 19.7}},
                      RangeBandModel{35.5, 1000, {0.352, -28.0}, {-0.332, 19.9}}};
  const std::string path = dir / "rig.yml";
  WriteRigFile(path, rig);
  const Rig back = ReadRigFile(path);
  ASSERT_TRUE(back.alpha_poly && back.beta_poly);
  EXPECT_EQ(cv::norm(back.alpha_poly->coefficients, a, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(back.beta_poly->coefficients, b, cv::NORM_INF), 0.0);
  ASSERT_EQ(back.range_models.size(), 2u);
  EXPECT_DOUBLE_EQ(back.range_models[1].min_disparity_px, 35.5);
  EXPECT_DOUBLE_EQ(back.range_models[1].max_disparity_px, 1000);
  EXPECT_DOUBLE_EQ(back.range_models[0].alpha.slope_deg_per_px, 0.351);
  EXPECT_DOUBLE_EQ(back.range_models[0].alpha.intercept_deg, -28.1);
  EXPECT_DOUBLE_EQ(back.range_models[1].beta.slope_deg_per_px, -0.332);
  EXPECT_DOUBLE_EQ(back.range_models[1].beta.intercept_deg, 19.9);
  // CONTRACT's own keys are still there for tools that know only those.
  EXPECT_DOUBLE_EQ(back.alpha_model->slope_deg_per_px, 0.35);
}

TEST(RigFile, MinimalRigHasNoOptionalParts) {
  testing::TempDir dir;
  const std::string path = dir / "rig.yml";
  WriteRigFile(path, Rig{});
  const Rig back = ReadRigFile(path);
  EXPECT_FALSE(back.camera_height_m.has_value());
  EXPECT_FALSE(back.alpha_model.has_value());
  EXPECT_FALSE(back.calibration.has_value());
}

struct BadRig {
  std::string name, body, expected;
  friend void PrintTo(const BadRig& b, std::ostream* os) { *os << b.name; }
};

class BadRigFile : public ::testing::TestWithParam<BadRig> {};

constexpr const char* kGood =
    "image_width: 160\nimage_height: 120\nbaseline_m: 0.5\nhfov_deg: 57.\nvfov_deg: 41.\n";

TEST_P(BadRigFile, OneLineNamingFileAndField) {
  testing::TempDir dir;
  const std::string path = dir / "rig.yml";
  {
    std::ofstream out(path);
    out << "%YAML:1.0\n" << GetParam().body;
  }
  try {
    ReadRigFile(path);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr(path));
    EXPECT_THAT(e.what(), HasSubstr(GetParam().expected));
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
  }
}

std::string Replace(std::string s, const std::string& from, const std::string& to) {
  s.replace(s.find(from), from.size(), to);
  return s;
}

INSTANTIATE_TEST_SUITE_P(
    Keys, BadRigFile,
    ::testing::Values(
        BadRig{"MissingBaseline", Replace(kGood, "baseline_m: 0.5\n", ""), "baseline_m: missing"},
        BadRig{"NegativeBaseline", Replace(kGood, "0.5", "-0.5"), "baseline_m"},
        BadRig{"NanBaseline", Replace(kGood, "0.5", ".nan"), "baseline_m"},
        BadRig{"FovOf180", Replace(kGood, "57.", "180."), "hfov_deg"},
        BadRig{"InfiniteVfov", Replace(kGood, "41.", ".inf"), "vfov_deg"},
        BadRig{"WrongType", Replace(kGood, "160", "wide"), "image_width: expected an integer"},
        BadRig{"ZeroHeight", Replace(kGood, "120", "0"), "image_height"},
        BadRig{"PartialCalibration",
               std::string(kGood) +
                   "M1: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 1., 0., 0., 0., 1., 0., 0., 0., 1. ]\n",
               "D1: missing"},
        BadRig{"AlphaModelShape",
               std::string(kGood) + "alpha_model: [ 1., 2., 3. ]\n", "alpha_model: expected 1x2"},
        BadRig{"RangeModelsShape",
               std::string(kGood) +
                   "range_models: !!opencv-matrix\n   rows: 1\n   cols: 4\n   dt: d\n   data: [ 0., 20., 0.3, -24. ]\n",
               "range_models: expected N x 6"},
        BadRig{"RangeModelsOverlap",
               std::string(kGood) +
                   "range_models: !!opencv-matrix\n   rows: 2\n   cols: 6\n   dt: d\n   data: [ 0., 20., 0.3, -24., -0.3, 18., 10., 30., 0.3, -24., -0.3, 18. ]\n",
               "range_models[1]: bands must be sorted"},
        BadRig{"AlphaPolyNotAMatrix", std::string(kGood) + "alpha_poly: 3.5\n",
               "alpha_poly: expected an opencv-matrix"},
        BadRig{"NotYaml", "this: [is: not, yaml", "rig.yml"},
        // OpenCV's parser never returned on this one (fuzz_rig_file timeout).
        BadRig{"GluedDocumentMarker", "---AML:0\n----th: 160\n",
               "line 2: malformed YAML"},
        // The same loop, reached by a top-level map that starts indented and
        // so ends at the first line in column 0 (fuzz_rig_file timeout).
        BadRig{"IndentedFirstKey", " t: d\nx---\n", "line 2: expected a key"},
        BadRig{"MarkerWithText", "--- image_width: 160\n", "line 2: malformed YAML"},
        BadRig{"SecondDocument", std::string(kGood) + "...\n-x\n", "line 7: a second YAML document"},
        BadRig{"TwoMarkers", "---\n---\n" + std::string(kGood), "line 3: a second YAML document"},
        BadRig{"ControlByte", Replace(kGood, "0.5", std::string("0.5\0", 4)), "line 4: control byte 0x00"},
        BadRig{"TopLevelSequence", "- 1\n- 2\n", "line 2: expected a key"}),
    [](const auto& info) { return info.param.name; });

// The shape check lets through what cv::FileStorage writes: a "---" line,
// comments, blank lines, CRLF line ends.
TEST(RigFile, AcceptsHandWrittenLayout) {
  testing::TempDir dir;
  const std::string path = dir / "rig.yml";
  {
    std::ofstream out(path, std::ios::binary);
    out << "%YAML:1.0\r\n# a hand-written rig\r\n--- # one document\r\n\r\n"
        << Replace(Replace(kGood, "\n", "\r\n"), "hfov_deg", "# the right camera\r\nhfov_deg");
  }
  const Rig rig = ReadRigFile(path);
  EXPECT_EQ(rig.image_width, 160);
  EXPECT_DOUBLE_EQ(rig.hfov_deg, 57.0);
}

TEST(RigFile, RefusesOtherFormatsThanYaml) {
  testing::TempDir dir;
  for (const std::string& body :
       {std::string("<?xml version=\"1.0\"?>\n<opencv_storage>\n</opencv_storage>\n"),
        std::string("{ \"image_width\": 160 }\n"), std::string(kGood)}) {
    const std::string path = dir / "rig.yml";
    {
      std::ofstream out(path, std::ios::binary);
      out << body;
    }
    try {
      ReadRigFile(path);
      FAIL() << body;
    } catch (const std::runtime_error& e) {
      EXPECT_THAT(e.what(), HasSubstr(path + ": line 1: not a YAML rig file"));
    }
  }
}

TEST(RigFile, SingularRotationIsRefused) {
  testing::TempDir dir;
  Rig rig;
  rig.calibration = Calibration();
  const std::string path = dir / "rig.yml";
  WriteRigFile(path, rig);
  // Corrupt R on disk.
  cv::FileStorage fs(path, cv::FileStorage::WRITE);
  fs << "image_width" << 160 << "image_height" << 120 << "baseline_m" << 0.5 << "hfov_deg" << 57.0
     << "vfov_deg" << 41.0;
  const OpenCvCalibration c = Calibration();
  fs << "M1" << c.M1 << "D1" << c.D1 << "M2" << c.M2 << "D2" << c.D2
     << "R" << cv::Mat(cv::Mat::zeros(3, 3, CV_64F)) << "T" << c.T;
  fs.release();
  try {
    ReadRigFile(path);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("R: not a rotation"));
  }
}

TEST(RigFile, MissingFileIsNamed) {
  try {
    ReadRigFile("/no/such/rig.yml");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("/no/such/rig.yml: no such file"));
  }
}

// OpenCV's samples/cpp/stereo_calib.cpp writes these two files.
TEST(RigFile, AcceptsOpenCvStereoCalibOutput) {
  testing::TempDir dir;
  const OpenCvCalibration c = Calibration();
  {
    cv::FileStorage fs(dir / "intrinsics.yml", cv::FileStorage::WRITE);
    fs << "M1" << c.M1 << "D1" << c.D1 << "M2" << c.M2 << "D2" << c.D2;
  }
  {
    cv::Mat R1, R2, P1, P2, Q;
    cv::stereoRectify(c.M1, c.D1, c.M2, c.D2, cv::Size(160, 120), c.R, c.T, R1, R2, P1, P2, Q);
    cv::FileStorage fs(dir / "extrinsics.yml", cv::FileStorage::WRITE);
    fs << "R" << c.R << "T" << c.T << "R1" << R1 << "R2" << R2 << "P1" << P1 << "P2" << P2 << "Q"
       << Q;
  }
  const Rig rig = ReadOpenCvStereoCalib(dir / "intrinsics.yml", dir / "extrinsics.yml", 160, 120);
  ASSERT_TRUE(rig.calibration.has_value());
  EXPECT_NEAR(rig.baseline_m, cv::norm(c.T), 1e-12);
  EXPECT_NEAR(rig.hfov_deg, 2 * std::atan(80.0 / 149.0) * 180 / CV_PI, 1e-9);
  EXPECT_EQ(rig.image_width, 160);
  // Without an image size the pair is incomplete.
  EXPECT_THROW(ReadOpenCvStereoCalib(dir / "intrinsics.yml", dir / "extrinsics.yml"),
               std::runtime_error);
}

}  // namespace
}  // namespace raven
