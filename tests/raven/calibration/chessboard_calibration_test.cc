// Chessboard stereo calibration: pairing of the sample naming, corners on
// a rendered board with known corners, and OpenCV's own sample pairs
// against the epipolar error of OpenCV's stereo_calib (0.445 px).
#include "raven/calibration/chessboard_calibration.h"

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "../testing/temp_dir.h"

namespace raven::calibration {
namespace {

namespace fs = std::filesystem;

void Touch(const fs::path& p) { std::ofstream(p) << "x"; }

TEST(ListChessboardPairs, PairsByTheDigitsInTheNames) {
  raven::testing::TempDir dir;
  for (const char* name : {"left01.jpg", "right01.jpg", "left2.png", "right02.png", "left10.JPG",
                           "right10.jpg", "left11.jpg", "right12.jpg", "notes.txt", "left3.txt"})
    Touch(dir.path() / name);
  const ChessboardImageList list = ListChessboardPairs(dir.path().string());
  ASSERT_EQ(list.pairs.size(), 2u);  // 01 and 10; "2" and "02" are different digits
  EXPECT_EQ(list.pairs[0].key, "01");
  EXPECT_EQ(fs::path(list.pairs[0].right).filename(), "right01.jpg");
  EXPECT_EQ(list.pairs[1].key, "10");
  EXPECT_EQ(list.unpaired.size(), 4u);  // left2.png, right02.png, left11.jpg, right12.jpg
}

TEST(ListChessboardPairs, RefusesAFolderWithoutPairs) {
  raven::testing::TempDir dir;
  Touch(dir.path() / "left01.jpg");
  EXPECT_THROW(ListChessboardPairs(dir.path().string()), std::runtime_error);
  EXPECT_THROW(ListChessboardPairs((dir.path() / "missing").string()), std::runtime_error);
}

// A 10 x 7 square board warped by a known homography: the corners found must
// be the warped grid points.
TEST(FindChessboard, SubpixelCornersOfAWarpedBoard) {
  const int square = 40;
  cv::Mat board(7 * square + 80, 10 * square + 80, CV_8UC1, cv::Scalar(255));  // 480 x 360
  for (int r = 0; r < 7; ++r)
    for (int c = 0; c < 10; ++c)
      if ((r + c) % 2 == 0)
        board(cv::Rect(40 + c * square, 40 + r * square, square, square)).setTo(cv::Scalar(0));
  const std::vector<cv::Point2f> from{{0, 0}, {479, 0}, {479, 359}, {0, 359}};
  const std::vector<cv::Point2f> to{{60, 50}, {560, 80}, {540, 420}, {90, 400}};
  const cv::Mat h = cv::getPerspectiveTransform(from, to);
  cv::Mat image;
  cv::warpPerspective(board, image, h, cv::Size(640, 480), cv::INTER_LINEAR, cv::BORDER_CONSTANT,
                      cv::Scalar(255));
  const auto corners = FindChessboard(image, ChessboardOptions{});
  ASSERT_TRUE(corners.has_value());
  ASSERT_EQ(corners->size(), 54u);
  // Inner corner (c, r) lies on the pixel boundary 40 + (c + 1) square,
  // i.e. at 40 + (c + 1) square - 1/2 in pixel-centre coordinates.
  std::vector<cv::Point2f> expected;
  for (int r = 0; r < 6; ++r)
    for (int c = 0; c < 9; ++c)
      expected.emplace_back(40.0f + (c + 1) * square - 0.5f, 40.0f + (r + 1) * square - 0.5f);
  std::vector<cv::Point2f> warped;
  cv::perspectiveTransform(expected, warped, h);
  // OpenCV may list the corners from either end of the board.
  double forward = 0, backward = 0;
  for (size_t i = 0; i < 54; ++i) {
    forward = std::max(forward, static_cast<double>(cv::norm((*corners)[i] - warped[i])));
    backward = std::max(backward, static_cast<double>(cv::norm((*corners)[53 - i] - warped[i])));
  }
  EXPECT_LT(std::min(forward, backward), 0.15);
}

TEST(ChessboardOptions, CheckNamesTheField) {
  ChessboardOptions o;
  o.board = cv::Size(6, 6);
  EXPECT_NE(o.Check().find("board"), std::string::npos);
  o = ChessboardOptions{};
  o.subpix_window_fraction = 0;
  EXPECT_NE(o.Check().find("subpix_window_fraction"), std::string::npos);
  o = ChessboardOptions{};
  o.outlier_factor = 0.5;
  EXPECT_NE(o.Check().find("outlier_factor"), std::string::npos);
}

std::string SampleDir() { return std::string(RAVEN_SOURCE_DIR) + "/data/opencv-samples"; }

TEST(CalibrateChessboard, BeatsOpenCvsStereoCalibSampleOnItsOwnPairs) {
  if (!fs::exists(fs::path(SampleDir()) / "left01.jpg"))
    GTEST_SKIP() << "OpenCV chessboard samples not in " << SampleDir()
                 << " (run scripts/fetch_samples.sh)";
  const ChessboardImageList list = ListChessboardPairs(SampleDir());
  ASSERT_GE(list.pairs.size(), 13u);
  const ChessboardResult r = CalibrateChessboard(list);
  EXPECT_EQ(r.pairs_found, 13);
  EXPECT_GE(r.pairs_used, 12);
  // OpenCV's stereo_calib on these pairs: RMS 0.634 px, epipolar 0.445 px.
  EXPECT_LT(r.rms_px, 0.634);
  EXPECT_LT(r.epipolar_px, 0.445);
  EXPECT_LT(r.sample_epipolar_px, 0.445);  // like for like: the sample's own measure
  EXPECT_LT(r.epipolar_px, 0.2);           // what we measured: 0.102
  ASSERT_TRUE(r.rig.calibration.has_value());
  EXPECT_LT(r.rig.calibration->T.at<double>(0), 0.0);  // camera 1 is the left one
  EXPECT_EQ(r.rig.image_width, 640);
  EXPECT_EQ(r.rig.Check(), "");
  for (const ChessboardPairReport& p : r.pairs)
    if (p.used) {
      EXPECT_LT(p.epipolar_px, 0.445) << p.key;
    }
}

}  // namespace
}  // namespace raven::calibration
