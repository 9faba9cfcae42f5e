// The simulator's geometry checked against an independent stereo matcher:
// on the ideal rig, OpenCV's semi-global block matcher (cv::StereoSGBM)
// must find, inside every large target, the disparity the truth states.
// This ties the rendered pixels, the truth records and the camera model
// together: an error in any of them (a half-pixel convention, a wrong sign,
// a baseline mix-up) moves the median by far more than 0.5 px.
#include <algorithm>
#include <cstdio>
#include <set>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "raven/sim/scenario.h"
#include "raven/sim/simulate.h"

namespace raven::sim {
namespace {

// Right-reference disparities: SGBM takes the left image as reference, so
// match the mirrored pair (mirror(right) as "left") and mirror back.
cv::Mat RightReferenceDisparity(const cv::Mat& left, const cv::Mat& right, int num_disparities) {
  cv::Mat ml, mr, d16;
  cv::flip(right, ml, 1);
  cv::flip(left, mr, 1);
  constexpr int kBlock = 5;
  auto sgbm = cv::StereoSGBM::create(0, num_disparities, kBlock, 8 * 3 * kBlock * kBlock,
                                     32 * 3 * kBlock * kBlock, 1, 0, 10, 0, 0,
                                     cv::StereoSGBM::MODE_SGBM);
  sgbm->compute(ml, mr, d16);
  cv::flip(d16, d16, 1);
  cv::Mat d;
  d16.convertTo(d, CV_32F, 1.0 / 16.0);  // invalid pixels become -1 (minDisparity - 1)
  return d;
}

TEST(SgbmAgreementTest, IdealRigDisparitiesInsideLargeTargetsMatchTruth) {
  SimulationOptions o = ScenarioOptions("ideal");
  o.width = 640;
  o.height = 480;
  o.aa = 2;  // keeps the test quick; the geometry does not depend on it
  Simulator sim(o);
  RenderedStereoFrame f;
  std::set<std::string> checked;
  // Frames where, in turn, merge-left, crosswalk and stop are large, with
  // the SUV in all of them.
  for (const int frame : {15, 38, 52}) {
    sim.Render(frame, &f);
    const cv::Mat disparity = RightReferenceDisparity(f.left, f.right, 96);
    for (const TruthObject& t : f.truth.objects) {
      int index = -1;
      for (size_t i = 0; i < sim.scene().objects.size(); ++i)
        if (sim.scene().objects[i].id == t.id) index = static_cast<int>(i);
      ASSERT_GE(index, 0);
      if (!sim.scene().objects[index].target || t.bbox.w < 30 || t.bbox.h < 30) continue;
      // Skip targets cut by the border or reaching the right-hand strip
      // that the mirrored SGBM leaves unmatched (numDisparities wide).
      if (t.bbox.x < 2 || t.bbox.x + t.bbox.w > o.width - 96) continue;
      // The target's interior: pixels it covers, eroded away from its edges
      // where the matching window straddles the background.
      cv::Mat mask = f.right_ids == index;
      cv::erode(mask, mask, cv::getStructuringElement(cv::MORPH_RECT, {9, 9}));
      std::vector<float> values;
      for (int y = 0; y < mask.rows; ++y)
        for (int x = 0; x < mask.cols; ++x)
          if (mask.at<uchar>(y, x) && disparity.at<float>(y, x) > 0)
            values.push_back(disparity.at<float>(y, x));
      ASSERT_GE(values.size(), 100u) << t.id << " frame " << frame;
      std::nth_element(values.begin(), values.begin() + values.size() / 2, values.end());
      const double median = values[values.size() / 2];
      EXPECT_NEAR(median, t.disparity_px, 0.5)
          << t.id << " frame " << frame << " at " << t.position_m[2] << " m";
      std::printf("  %-14s frame %2d  z %6.2f m  truth %6.2f px  SGBM median %6.2f px  (%zu px)\n",
                  t.id.c_str(), frame, t.position_m[2], t.disparity_px, median, values.size());
      checked.insert(t.label);
    }
  }
  EXPECT_TRUE(checked.count("vehicle"));
  EXPECT_GE(checked.size(), 3u) << "the SUV and at least two signs";
}

}  // namespace
}  // namespace raven::sim
