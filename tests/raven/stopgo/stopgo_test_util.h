// Hand-made inputs for the Stop&Go stage tests: feature tables from lists
// of (row, column, class), and point sets with known geometry.
#pragma once

#include <algorithm>
#include <cmath>
#include <tuple>
#include <vector>

#include <opencv2/core.hpp>

#include "raven/features/contrast_class.h"
#include "raven/features/feature_set.h"
#include "raven/stopgo/feature_table.h"
#include "raven/stopgo/points.h"

namespace raven::stopgo::test {

struct HandFeature {
  int row, column, contrast_class;
};

// A FeatureSet of the given size holding exactly these features (any
// order; sorted row-major as the extraction produces them).
inline FeatureSet MakeFeatureSet(cv::Size size, std::vector<HandFeature> features) {
  std::sort(features.begin(), features.end(), [](const HandFeature& a, const HandFeature& b) {
    return std::tie(a.row, a.column) < std::tie(b.row, b.column);
  });
  FeatureSet set;
  set.classes = cv::Mat(size, CV_8UC1, cv::Scalar(kNoFeature));
  for (const HandFeature& f : features) {
    set.classes.at<uint8_t>(f.row, f.column) = static_cast<uint8_t>(f.contrast_class);
    set.points.emplace_back(f.column, f.row);
  }
  return set;
}

inline FeatureTable MakeTable(cv::Size size, const std::vector<HandFeature>& features) {
  FeatureTable table;
  table.Build(MakeFeatureSet(size, features));
  return table;
}

// Two valid classes that are not neighbours and one that neighbours the
// first: a vertical edge darker on the left (l = 0, r = 2, t = b = same),
// the mirror edge, and the first with its top neighbour one step lighter.
inline constexpr int kEdgeClass = ContrastClassOf(kDigitSame, kDigitSame, kDigitDarker, kDigitLighter);
inline constexpr int kMirrorClass = ContrastClassOf(kDigitSame, kDigitSame, kDigitLighter, kDigitDarker);
inline constexpr int kEdgeNeighbourClass =
    ContrastClassOf(kDigitLighter, kDigitSame, kDigitDarker, kDigitLighter);

// A point as the pipeline would make it for an ideal pinhole rig: right
// pixel (u, v), integer disparity d, focal length f px, baseline s m,
// principal point (cx, cy).
inline FeaturePoint PinholePoint(int u, int v, int d, double f = 600, double s = 0.5, double cx = 319.5,
                                 double cy = 239.5) {
  FeaturePoint p;
  p.column = static_cast<int16_t>(u);
  p.row = static_cast<int16_t>(v);
  p.disparity_px = static_cast<int16_t>(d);
  const double z = f * s / d;
  p.z_m = static_cast<float>(z);
  p.x_m = static_cast<float>((u - cx) * z / f);
  p.y_m = static_cast<float>((cy - v) * z / f);
  return p;
}

}  // namespace raven::stopgo::test
