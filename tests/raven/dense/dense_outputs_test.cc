#include "raven/dense/dense_outputs.h"

#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <numbers>

#include <gtest/gtest.h>

#include "../testing/temp_dir.h"
#include "synthetic_stereo.h"

namespace raven::dense {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

TEST(ColouriseDisparity, UnknownIsBlackAndEqualDisparitiesShareAColour) {
  cv::Mat d = (cv::Mat_<float>(1, 4) << 2.0f, kInf, 2.0f, 40.0f);
  cv::Mat out;
  ColouriseDisparity(d, {}, out);
  ASSERT_EQ(out.type(), CV_8UC3);
  EXPECT_EQ(out.at<cv::Vec3b>(0, 1), cv::Vec3b(0, 0, 0));
  EXPECT_EQ(out.at<cv::Vec3b>(0, 0), out.at<cv::Vec3b>(0, 2));
  EXPECT_NE(out.at<cv::Vec3b>(0, 0), out.at<cv::Vec3b>(0, 3));
  // Turbo: far (small disparity) blue-ish, near red-ish.
  EXPECT_GT(out.at<cv::Vec3b>(0, 0)[0], out.at<cv::Vec3b>(0, 0)[2]);
  EXPECT_GT(out.at<cv::Vec3b>(0, 3)[2], out.at<cv::Vec3b>(0, 3)[0]);
  // A fixed range clamps.
  ColouriseOptions fixed;
  fixed.min_disparity_px = 0;
  fixed.max_disparity_px = 10;
  const uchar* data = out.data;
  ColouriseDisparity(d, fixed, out);
  EXPECT_EQ(out.data, data);  // reused
  cv::Mat top;
  ColouriseDisparity((cv::Mat_<float>(1, 1) << 10.0f), fixed, top);
  EXPECT_EQ(out.at<cv::Vec3b>(0, 3), top.at<cv::Vec3b>(0, 0));
  EXPECT_THROW(ColouriseDisparity(cv::Mat(1, 1, CV_8UC1), {}, out), std::invalid_argument);
}

TEST(DenseFocalLengthPx, ViewAngleModelScaledToTheImage) {
  Rig rig;
  rig.image_width = 640;
  rig.image_height = 480;
  rig.hfov_deg = 90.0;
  EXPECT_NEAR(DenseFocalLengthPx(rig, 640), 320.0, 1e-9);
  EXPECT_NEAR(DenseFocalLengthPx(rig, 320), 160.0, 1e-9);
  rig.baseline_m = -1;
  EXPECT_THROW(DenseFocalLengthPx(rig, 640), std::invalid_argument);
}

TEST(DisparityToDepth, FocalTimesBaselineOverDisparity) {
  cv::Mat d = (cv::Mat_<float>(1, 4) << 10.0f, 0.0f, kInf, 2.5f), z;
  DisparityToDepth(d, 500.0, 0.2, z);
  EXPECT_FLOAT_EQ(z.at<float>(0, 0), 10.0f);
  EXPECT_TRUE(std::isinf(z.at<float>(0, 1)));
  EXPECT_TRUE(std::isinf(z.at<float>(0, 2)));
  EXPECT_FLOAT_EQ(z.at<float>(0, 3), 40.0f);
  EXPECT_THROW(DisparityToDepth(d, 0.0, 0.2, z), std::invalid_argument);
}

TEST(WritePointCloudPly, PointsInTheRightCameraFrame) {
  raven::testing::TempDir dir;
  // 5x3 map; only (x=4, y=0) with d = 2 and (x=1, y=2) with d = 4 known.
  cv::Mat d(3, 5, CV_32FC1, cv::Scalar(kInf));
  d.at<float>(0, 4) = 2.0f;
  d.at<float>(2, 1) = 4.0f;
  cv::Mat colour(3, 5, CV_8UC3, cv::Scalar(10, 20, 30));  // BGR
  const double f = 100.0, b = 0.5;
  const std::string path = dir / "c.ply";
  const PointCloudStats stats = WritePointCloudPly(path, d, colour, f, b);
  EXPECT_EQ(stats.points, 2);
  std::ifstream in(path, std::ios::binary);
  std::string contents((std::istreambuf_iterator<char>(in)), {});
  const std::string end = "end_header\n";
  const size_t body = contents.find(end);
  ASSERT_NE(body, std::string::npos);
  const std::string header = contents.substr(0, body);
  EXPECT_NE(header.find("format binary_little_endian 1.0"), std::string::npos);
  EXPECT_NE(header.find("element vertex 2"), std::string::npos);
  ASSERT_EQ(contents.size(), body + end.size() + 2 * 15);
  const char* p = contents.data() + body + end.size();
  float xyz[3];
  std::memcpy(xyz, p, 12);
  // Left pixel (4, 0), d = 2: right pixel (2, 0); cx = 2, cy = 1; z = 25.
  EXPECT_FLOAT_EQ(xyz[2], 25.0f);
  EXPECT_FLOAT_EQ(xyz[0], 0.0f);                      // right column 2 is the centre column
  EXPECT_FLOAT_EQ(xyz[1], static_cast<float>(1 * 25.0 / f));  // row 0 is above the centre: y up
  EXPECT_EQ(static_cast<unsigned char>(p[12]), 30);  // red first
  EXPECT_EQ(static_cast<unsigned char>(p[14]), 10);
  std::memcpy(xyz, p + 15, 12);
  // Left pixel (1, 2), d = 4: right column -3, i.e. 5 px left of centre, z = 12.5.
  EXPECT_FLOAT_EQ(xyz[2], 12.5f);
  EXPECT_FLOAT_EQ(xyz[0], static_cast<float>(-5 * 12.5 / f));
  EXPECT_FLOAT_EQ(xyz[1], static_cast<float>(-1 * 12.5 / f));
  // The same point from the left camera, shifted by the baseline: the left
  // camera sits at x = -b, so X = X_left - b.
  EXPECT_NEAR(xyz[0], (1 - 2.0) * 12.5 / f - b, 1e-6);
  // A depth limit drops the far point.
  EXPECT_EQ(WritePointCloudPly(path, d, colour, f, b, -1, -1, 20.0).points, 1);
}

TEST(DenseDepthView, OneCallGivesTheMatchersMapColouredOnAFixedScale) {
  const testing::SyntheticPair p = testing::MakePlanes(96, 48, 5.0, 14.0, cv::Rect(30, 12, 30, 20), 7);
  DenseOptions options;
  options.max_disparity = 31;
  options.hole_fill = HoleFill::kNone;  // so that some pixels are unknown
  options.threads = 2;
  DenseDepthView view(options);
  EXPECT_EQ(view.colour().min_disparity_px, 0.0);
  EXPECT_EQ(view.colour().max_disparity_px, 31.0);
  const cv::Mat& bgr = view.Update(p.left, p.right);
  ASSERT_EQ(bgr.type(), CV_8UC3);
  ASSERT_EQ(bgr.size(), p.left.size());
  // The same map as a plain matcher's, coloured on the search range.
  DenseMatcher matcher(options);
  const DenseResult plain = matcher.Compute(p.left, p.right);
  EXPECT_EQ(cv::norm(plain.disparity_px, view.result().disparity_px, cv::NORM_INF), 0.0);
  cv::Mat expected;
  ColouriseDisparity(plain.disparity_px, ColouriseForRange(options), expected);
  EXPECT_EQ(cv::norm(expected, bgr, cv::NORM_INF), 0.0);
  int unknown = 0;
  for (int y = 0; y < bgr.rows; ++y)
    for (int x = 0; x < bgr.cols; ++x)
      if (!std::isfinite(view.result().disparity_px.at<float>(y, x))) {
        ++unknown;
        EXPECT_EQ(bgr.at<cv::Vec3b>(y, x), cv::Vec3b(0, 0, 0));
      }
  EXPECT_GT(unknown, 0);  // at least the left border columns
  // The next frame reuses the view image and the result's maps.
  const uchar* data = bgr.data;
  const uchar* disparity = view.result().disparity_px.data;
  EXPECT_EQ(view.Update(p.left, p.right).data, data);
  EXPECT_EQ(view.result().disparity_px.data, disparity);
  EXPECT_GE(view.colour_ms(), 0.0);
  EXPECT_THROW(view.Update(p.left, p.right.colRange(0, 50)), std::invalid_argument);
  DenseOptions bad = options;
  bad.threads = 0;
  EXPECT_THROW(DenseDepthView{bad}, std::invalid_argument);
  ColouriseOptions no_such_map;
  no_such_map.colormap = 1000;
  EXPECT_THROW(DenseDepthView(options, no_such_map), std::invalid_argument);
}

}  // namespace
}  // namespace raven::dense
