// The road-patch test (match/road_patch.h) on a synthetic scene: a textured
// flat road whose disparity grows row by row, b (row - horizon) / camera
// height, and a textured box standing on it at one disparity.
#include "raven/match/road_patch.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

namespace raven {
namespace {

constexpr int kWidth = 160, kHeight = 120;
constexpr double kHorizon = 59.5, kBaseline = 0.5, kCameraHeight = 1.5;
const cv::Rect kBox(60, 70, 20, 20);  // right-image pixels
constexpr double kBoxDisparity = 6.0;

double RoadDisparity(double row) { return std::max(0.5, kBaseline * (row - kHorizon) / kCameraHeight); }

struct Scene {
  cv::Mat left, right;
};

// The right image is a texture; the left sees every surface shifted right
// by its disparity (left x = right x + d): the box by kBoxDisparity, the rest
// by the road's disparity at its row.
Scene MakeScene() {
  Scene s;
  s.right.create(kHeight, kWidth, CV_8UC3);
  cv::RNG rng(7);
  rng.fill(s.right, cv::RNG::UNIFORM, 20, 236);
  cv::GaussianBlur(s.right, s.right, cv::Size(0, 0), 1.0);
  cv::Mat map_x(kHeight, kWidth, CV_32F), map_y(kHeight, kWidth, CV_32F);
  for (int y = 0; y < kHeight; ++y)
    for (int x = 0; x < kWidth; ++x) {
      const bool on_box = y >= kBox.y && y < kBox.y + kBox.height && x - kBoxDisparity >= kBox.x &&
                          x - kBoxDisparity < kBox.x + kBox.width;
      map_x.at<float>(y, x) = static_cast<float>(x - (on_box ? kBoxDisparity : RoadDisparity(y)));
      map_y.at<float>(y, x) = static_cast<float>(y);
    }
  cv::remap(s.right, s.left, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_REFLECT);
  return s;
}

bool Patch(const Scene& s, const cv::Rect& window, double disparity, const RoadPatchOptions& options = {},
          std::optional<double> camera_height = kCameraHeight) {
  CorrespondenceWorkspace ws;  // unit colour gains
  return IsRoadPatch(s.left, s.right, window, disparity, kBaseline, camera_height, options, CorrespondenceOptions{},
                     ws);
}

TEST(RoadPatch, ARoadPatchIsToldFromAStandingBox) {
  const Scene s = MakeScene();
  // A road window matched as one at its middle row's disparity.
  const cv::Rect road(100, 80, 14, 10);
  EXPECT_TRUE(Patch(s, road, RoadDisparity(84.5)));
  // The same, matched at its lower rows' disparity (what a phantom shows).
  EXPECT_TRUE(Patch(s, road, RoadDisparity(88.0)));
  // The box: every row at one disparity.
  EXPECT_FALSE(Patch(s, cv::Rect(62, 72, 14, 14), kBoxDisparity));
  EXPECT_FALSE(Patch(s, cv::Rect(64, 76, 12, 10), kBoxDisparity));
}

TEST(RoadPatch, OffShortOrWithoutACameraHeightIsNeverARoadPatch) {
  const Scene s = MakeScene();
  const cv::Rect road(100, 80, 14, 10);
  RoadPatchOptions off;
  off.fraction = 0;
  EXPECT_FALSE(Patch(s, road, RoadDisparity(84.5), off));
  EXPECT_FALSE(Patch(s, road, RoadDisparity(84.5), {}, 0.0));
  EXPECT_FALSE(Patch(s, road, RoadDisparity(84.5), {}, std::nullopt));
  // Shorter than min_height_px (6): not tested.
  EXPECT_FALSE(Patch(s, cv::Rect(100, 82, 14, 5), RoadDisparity(84.5)));
  // A stricter test (the full road step and more) keeps it.
  RoadPatchOptions strict;
  strict.fraction = 1.5;
  EXPECT_FALSE(Patch(s, road, RoadDisparity(84.5), strict));
}

TEST(RoadPatch, OptionsCheckNamesTheField) {
  RoadPatchOptions o;
  o.fraction = -1;
  EXPECT_NE(o.Check().find("fraction"), std::string::npos);
  RoadPatchOptions h;
  h.min_height_px = 1;
  EXPECT_NE(h.Check().find("min_height_px"), std::string::npos);
  EXPECT_TRUE(RoadPatchOptions{}.Check().empty());
}

}  // namespace
}  // namespace raven
