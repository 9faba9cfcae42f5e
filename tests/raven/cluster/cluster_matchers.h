// Matchers for the clustering tests that say what failed.
#pragma once

#include <gmock/gmock.h>

#include <opencv2/core.hpp>
#include <sstream>
#include <string>

#include "synthetic_scene.h"

namespace raven::testing {

inline std::string RectString(const cv::Rect& r) {
  std::ostringstream s;
  s << "[" << r.x << ", " << r.y << ", " << r.width << ", " << r.height << "]";
  return s.str();
}

// Matches a cv::Rect whose every edge is within tolerance_px of expected's.
MATCHER_P2(RectNear, expected, tolerance_px,
           "has every edge within " + ::testing::PrintToString(tolerance_px) + " px of " +
               RectString(expected)) {
  const cv::Rect actual = arg;
  const int d = EdgeDistancePx(actual, expected);
  *result_listener << "rect " << RectString(actual) << ", edges up to " << d << " px off";
  return d <= tolerance_px;
}

}  // namespace raven::testing
