// The heads-up display and the top-down map: boxes land where the detections
// say, in the documented colours; the map places objects by range.
#include "raven/live/hud.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

namespace raven::live {
namespace {

Detection MakeDetection(double x, double y, double w, double h, double z_m, bool labelled) {
  Detection d;
  d.bbox = {x, y, w, h};
  d.position_m = {0.5, 0.0, z_m};
  d.size_m = {1.0, 1.0};
  if (labelled) d.label = "stop";
  d.score = 0.9;
  return d;
}

// Counts pixels of `colour` (exactly) on the outline of rect.
int OutlineHits(const cv::Mat& img, const cv::Rect& rect, const cv::Vec3b& colour) {
  int hits = 0;
  for (int x = rect.x; x < rect.x + rect.width; ++x)
    for (int y : {rect.y, rect.y + rect.height - 1})
      if (img.at<cv::Vec3b>(y, x) == colour) ++hits;
  return hits;
}

TEST(Hud, BoxesAreDrawnAtTheScaledBoxInTheLabelColours) {
  const cv::Mat right(120, 160, CV_8UC3, cv::Scalar(128, 128, 128));
  const std::vector<Detection> objects = {MakeDetection(20, 30, 20, 16, 12.0, true),
                                          MakeDetection(100, 60, 24, 20, 30.0, false)};
  HudOptions options;
  cv::Mat out;
  const HudLayout layout = DrawHud(right, objects, HudStatus{}, options, out);
  EXPECT_EQ(layout.scale, 4);
  EXPECT_EQ(layout.image_rect, cv::Rect(0, 0, 640, 480));
  EXPECT_GT(layout.map_rect.width, 0);
  EXPECT_GT(layout.status_rect.height, 0);
  EXPECT_EQ(out.cols, 640 + layout.map_rect.width);
  const cv::Rect green(80, 120, 80, 64), yellow(400, 240, 96, 80);
  EXPECT_GT(OutlineHits(out, green, cv::Vec3b(60, 220, 60)), 80);
  EXPECT_GT(OutlineHits(out, yellow, cv::Vec3b(0, 230, 255)), 80);
  // The gray image elsewhere is untouched.
  EXPECT_EQ(out.at<cv::Vec3b>(400, 40), cv::Vec3b(128, 128, 128));
}

TEST(Hud, OverlaysCanBeTurnedOff) {
  const cv::Mat right(120, 160, CV_8UC3, cv::Scalar(128, 128, 128));
  const std::vector<Detection> objects = {MakeDetection(20, 30, 20, 16, 12.0, true)};
  HudOptions options;
  options.draw_objects = false;
  options.draw_map = false;
  options.draw_status = false;
  cv::Mat out;
  const HudLayout layout = DrawHud(right, objects, HudStatus{}, options, out);
  EXPECT_EQ(out.size(), cv::Size(640, 480));
  EXPECT_TRUE(layout.map_rect.empty());
  EXPECT_EQ(OutlineHits(out, cv::Rect(80, 120, 80, 64), cv::Vec3b(60, 220, 60)), 0);
}

TEST(Hud, RejectsBadInput) {
  cv::Mat out;
  HudOptions options;
  EXPECT_THROW(DrawHud(cv::Mat(), {}, HudStatus{}, options, out), std::invalid_argument);
  EXPECT_THROW(DrawHud(cv::Mat(10, 10, CV_8UC1), {}, HudStatus{}, options, out),
               std::invalid_argument);
  options.map.ring_step_m = 0;
  EXPECT_NE(options.Check().find("map.ring_step_m"), std::string::npos);
  EXPECT_THROW(DrawHud(cv::Mat(10, 10, CV_8UC3), {}, HudStatus{}, options, out),
               std::invalid_argument);
}

// The map: a near object is drawn lower (closer to the rig) than a far one,
// and left/right follow x.
TEST(TopDownMap, PlacesObjectsByRangeAndSide) {
  TopDownMapOptions options;
  options.hfov_deg = 57;
  auto centroid = [&](const Detection& d) {
    cv::Mat panel(360, 270, CV_8UC3);
    DrawTopDownMap({d}, options, panel);
    cv::Mat mask;
    cv::inRange(panel, cv::Scalar(60, 220, 60), cv::Scalar(60, 220, 60), mask);
    const cv::Moments m = cv::moments(mask, true);
    EXPECT_GT(m.m00, 3) << "object drawn";
    return cv::Point2d(m.m10 / m.m00, m.m01 / m.m00);
  };
  Detection near = MakeDetection(0, 0, 1, 1, 10.0, true), far = MakeDetection(0, 0, 1, 1, 40.0, true);
  near.position_m[0] = -3;
  far.position_m[0] = 5;
  const cv::Point2d a = centroid(near), b = centroid(far);
  // 30 m apart at (270 / 2 - 4) / 60 = 2.18 px/m (the half width limits the scale): 65 px.
  EXPECT_NEAR(a.y - b.y, 65, 6);
  EXPECT_LT(a.x, 135);       // left of the rig (centre column 135)
  EXPECT_GT(b.x, 135);
}

TEST(TopDownMap, RejectsSmallPanels) {
  cv::Mat panel(20, 20, CV_8UC3);
  EXPECT_THROW(DrawTopDownMap({}, TopDownMapOptions{}, panel), std::invalid_argument);
}

}  // namespace
}  // namespace raven::live
