// Table 4.1 reproduced: rows, their ordering by accuracy on a camera with
// known distortion, and the formats.
#include "raven/calibration/calibration_report.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "synthetic_targets.h"

namespace raven::calibration {
namespace {

using ::testing::HasSubstr;

// The simulator's raven optics as an OpenCV camera, seen exactly.
std::vector<CrosshairSample> DistortedSamples() {
  const cv::Matx33d k(160.8, 0, 79.5, 0, 168.6, 59.5, 0, 0, 1);
  const cv::Mat d = (cv::Mat_<double>(1, 5) << -0.17, 0.025, 0, 0, 0);
  return testing::SamplesFromOpenCv(k, d, 0.5, testing::ThesisTargetGrid());
}

const ReportRow* Find(const CalibrationReport& r, const std::string& prefix) {
  for (const ReportRow& row : r.rows)
    if (row.model.rfind(prefix, 0) == 0) return &row;
  return nullptr;
}

TEST(CalibrationReport, RowsAndTheirOrderOnADistortedCamera) {
  const CalibrationReport r = BuildCalibrationReport(Rig{}, DistortedSamples());
  EXPECT_EQ(r.targets, 60);
  const ReportRow* published = Find(r, "Thesis: after");
  ASSERT_NE(published, nullptr);
  EXPECT_DOUBLE_EQ((*published->published)[2], 0.0242);
  const ReportRow* ideal = Find(r, "Ideal, eq. 3-7 + eq. 3-12 corrected");
  const ReportRow* printed = Find(r, "Ideal, eq. 3-7 + eq. 3-12 as printed");
  const ReportRow* linear = Find(r, "First-order");
  const ReportRow* poly = Find(r, "Polynomial alpha(u, v), beta(u, v), degree 3");
  const ReportRow* opencv = Find(r, "OpenCV model (k1, k2)");
  ASSERT_TRUE(ideal && printed && linear && poly && opencv);
  EXPECT_FALSE(ideal->cross_validated.has_value());  // nothing fitted
  ASSERT_TRUE(linear->cross_validated.has_value());
  // The printed eq. 3-12 halves y; the corrected one does not.
  EXPECT_GT(printed->errors->y, 5 * ideal->errors->y);
  // Each better model improves z; OpenCV's own model of the camera is exact.
  EXPECT_LT(linear->errors->z, ideal->errors->z);
  EXPECT_LT(poly->errors->z, linear->errors->z);
  EXPECT_LT(opencv->errors->z, 1e-4);
  EXPECT_LT(poly->cross_validated->z, 0.01);
  // Out of sample a model cannot do better than in sample by much.
  EXPECT_GT(linear->cross_validated->z, 0.9 * linear->errors->z);
  EXPECT_EQ(Find(r, "OpenCV model, chessboard"), nullptr);  // none given
}

TEST(CalibrationReport, ChessboardRowAndFormats) {
  const auto samples = DistortedSamples();
  CalibrationReportOptions o;
  o.cross_validate = false;
  Rig board;
  OpenCvCalibration c;
  c.M1 = (cv::Mat_<double>(3, 3) << 160.8, 0, 79.5, 0, 168.6, 59.5, 0, 0, 1);
  c.M2 = c.M1.clone();
  c.D1 = (cv::Mat_<double>(1, 5) << -0.17, 0.025, 0, 0, 0);
  c.D2 = c.D1.clone();
  c.R = cv::Mat::eye(3, 3, CV_64F);
  c.T = (cv::Mat_<double>(3, 1) << -0.5, 0, 0);
  board.calibration = c;
  o.chessboard_rig = board;
  const CalibrationReport r = BuildCalibrationReport(Rig{}, samples, o);
  const ReportRow* row = Find(r, "OpenCV model, chessboard");
  ASSERT_NE(row, nullptr);
  EXPECT_LT(row->errors->z, 1e-6);  // the true cameras
  const std::string text = FormatCalibrationReport(r);
  EXPECT_THAT(text, HasSubstr("| model | parameters | x | y | z |"));
  EXPECT_THAT(text, HasSubstr("| Thesis: before (ideal model) | published (Formwalt 2000, Table 4.1) | 2.96 | 1.50 | 42.55 |"));
  EXPECT_THAT(text, HasSubstr("eq. 4-1"));
  const nlohmann::json j = CalibrationReportJson(r);
  EXPECT_EQ(j["targets"], 60);
  EXPECT_EQ(j["rows"].size(), r.rows.size());
  EXPECT_FALSE(j["rows"][2].contains("loo"));
  o.chessboard_rig->calibration.reset();
  EXPECT_THROW(BuildCalibrationReport(Rig{}, samples, o), std::invalid_argument);
}

TEST(CalibrationReport, NeedsTwelveTargets) {
  auto samples = DistortedSamples();
  samples.resize(11);
  EXPECT_THROW(BuildCalibrationReport(Rig{}, samples), std::invalid_argument);
}

}  // namespace
}  // namespace raven::calibration
