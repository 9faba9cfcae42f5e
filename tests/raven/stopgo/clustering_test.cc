// Clustering by range (A.5, Figures A.11, A.12) on synthetic point sets:
// rectangles of features at known disparities on a 640x480 pinhole rig
// (f = 600 px, s = 0.5 m).
#include "raven/stopgo/clustering.h"

#include <algorithm>
#include <random>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "stopgo_test_util.h"

namespace raven::stopgo {
namespace {

const cv::Size kImage(640, 480);
constexpr double kBaseline = 0.5;

// Features of a rectangle, like the edges of a sign: both side columns of
// every row, plus an inner feature every `inner_step` px on every second
// row (2 px: close enough for the 2-px link gap to hold them together).
void AddBlock(std::vector<FeaturePoint>& points, cv::Rect r, int disparity, int inner_step = 2) {
  for (int v = r.y; v < r.y + r.height; ++v) {
    points.push_back(test::PinholePoint(r.x, v, disparity));
    points.push_back(test::PinholePoint(r.x + r.width - 1, v, disparity));
    if ((v - r.y) % 2 == 0)
      for (int u = r.x + inner_step; u < r.x + r.width - 1; u += inner_step)
        points.push_back(test::PinholePoint(u, v, disparity));
  }
}

std::vector<RangeObject> Cluster(const std::vector<FeaturePoint>& points, const ClusteringOptions& options = {},
                                 ClusteringResult* result = nullptr) {
  std::vector<RangeObject> objects;
  ClusteringWorkspace ws;
  const ClusteringResult r = ClusterByRange(points, kImage, kBaseline, options, objects, ws);
  if (result) *result = r;
  return objects;
}

TEST(StopGoSegmentPeaks, LocalMaximaWithTheirFoothills) {
  std::vector<int> peak_of_bin;
  //                     0  1  2  3  4  5  6  7  8  9
  EXPECT_EQ(SegmentPeaks({0, 2, 5, 3, 1, 4, 6, 2, 0, 3}, peak_of_bin), 3);
  EXPECT_EQ(peak_of_bin, (std::vector<int>{-1, 0, 0, 0, 0, 1, 1, 1, -1, 2}));
  EXPECT_EQ(SegmentPeaks({4, 4, 4}, peak_of_bin), 1);  // a plateau is one peak
  EXPECT_EQ(SegmentPeaks({1, 3, 3, 2, 2, 5}, peak_of_bin), 2);
  EXPECT_EQ(peak_of_bin, (std::vector<int>{0, 0, 0, 0, 0, 1}));
  EXPECT_EQ(SegmentPeaks({0, 0}, peak_of_bin), 0);
  EXPECT_EQ(SegmentPeaks({}, peak_of_bin), 0);
}

TEST(StopGoClustering, OneObjectLocatedByItsFeatures) {
  std::vector<FeaturePoint> points;
  AddBlock(points, cv::Rect(100, 200, 30, 20), 20);
  ClusteringResult r;
  const std::vector<RangeObject> objects = Cluster(points, {}, &r);
  ASSERT_EQ(objects.size(), 1u);
  EXPECT_EQ(objects[0].rect, cv::Rect(100, 200, 30, 20));
  EXPECT_DOUBLE_EQ(objects[0].mean_disparity_px, 20.0);
  EXPECT_EQ(objects[0].features, static_cast<int>(points.size()));
  EXPECT_NEAR(objects[0].mean_point_m.z(), 600 * 0.5 / 20, 1e-4);  // 15 m
  EXPECT_EQ(r.objects, 1);
  EXPECT_EQ(r.features_used, static_cast<int>(points.size()));
  EXPECT_EQ(r.peaks, 1);
}

// Objects at different ranges are different z-histogram peaks even where
// they overlap on the image plane (Figure A.11's point: range separates
// them, x and y do not).
TEST(StopGoClustering, RangeSeparatesOverlappingObjects) {
  std::vector<FeaturePoint> points;
  AddBlock(points, cv::Rect(100, 200, 40, 30), 10);  // 30 m
  AddBlock(points, cv::Rect(110, 210, 20, 20), 30);  // 10 m, in front
  const std::vector<RangeObject> objects = Cluster(points);
  ASSERT_EQ(objects.size(), 2u);
  EXPECT_DOUBLE_EQ(objects[0].mean_disparity_px, 10.0);  // far first
  EXPECT_EQ(objects[0].rect, cv::Rect(100, 200, 40, 30));
  EXPECT_DOUBLE_EQ(objects[1].mean_disparity_px, 30.0);
  EXPECT_EQ(objects[1].rect, cv::Rect(110, 210, 20, 20));
}

// Foothills belong to their peak: features one disparity step off (the
// quantisation of an edge's position) join the object, and the object's
// disparity is their mean.
TEST(StopGoClustering, FoothillsJoinTheirPeak) {
  std::vector<FeaturePoint> points;
  AddBlock(points, cv::Rect(300, 100, 24, 24), 12);  // the peak
  const size_t peak = points.size();
  for (int v = 100; v < 124; v += 3) {
    points.push_back(test::PinholePoint(301, v, 11));
    points.push_back(test::PinholePoint(322, v, 13));
  }
  const size_t foothills = points.size() - peak;
  ClusteringResult r;
  const std::vector<RangeObject> objects = Cluster(points, {}, &r);
  EXPECT_EQ(r.peaks, 1);
  ASSERT_EQ(objects.size(), 1u);
  EXPECT_EQ(objects[0].features, static_cast<int>(points.size()));
  EXPECT_NEAR(objects[0].mean_disparity_px, 12.0, 1e-9);  // symmetric foothills
  EXPECT_GT(foothills, 0u);
}

TEST(StopGoClustering, ImagePlaneSplitSeparatesObjectsAtOneRange) {
  std::vector<FeaturePoint> points;
  AddBlock(points, cv::Rect(50, 200, 30, 30), 20);   // left verge
  AddBlock(points, cv::Rect(500, 200, 30, 30), 20);  // right verge, same range
  EXPECT_EQ(Cluster(points).size(), 2u);
  ClusteringOptions thesis;
  thesis.split_image_plane = false;
  const std::vector<RangeObject> pooled = Cluster(points, thesis);
  ASSERT_EQ(pooled.size(), 1u);  // the thesis's z-histogram alone: one object
  EXPECT_EQ(pooled[0].rect, cv::Rect(50, 200, 480, 30));
}

// Features that touch on the image plane but lie several disparity bins
// apart within one peak (here 20 and 24, joined into one peak by runs of
// scattered features at 21-23, fewer at each step) are not linked.
TEST(StopGoClustering, LinksOnlyNeighbouringDisparityBins) {
  std::vector<FeaturePoint> points;
  AddBlock(points, cv::Rect(100, 100, 30, 30), 20);
  for (int d = 21; d <= 23; ++d)
    for (int k = 0; k < 30 - 5 * (d - 21); ++k)
      points.push_back(test::PinholePoint(20 + 10 * k, 200 + 40 * (d - 21), d));
  AddBlock(points, cv::Rect(130, 100, 10, 4), 24);  // adjoins the first block on the image
  ClusteringOptions options;
  options.min_features = 4;
  ClusteringResult r;
  const std::vector<RangeObject> objects = Cluster(points, options, &r);
  EXPECT_EQ(r.peaks, 1);
  ASSERT_EQ(objects.size(), 2u);
  EXPECT_DOUBLE_EQ(objects[0].mean_disparity_px, 20.0);
  EXPECT_EQ(objects[0].rect, cv::Rect(100, 100, 30, 30));
  EXPECT_DOUBLE_EQ(objects[1].mean_disparity_px, 24.0);
  EXPECT_EQ(objects[1].rect, cv::Rect(130, 100, 10, 4));
}

// A sign on its post: the post's rows are narrow and are trimmed off the
// rectangle; without trimming it stretches far below the sign.
TEST(StopGoClustering, TrimsThinAppendages) {
  std::vector<FeaturePoint> points;
  AddBlock(points, cv::Rect(200, 100, 40, 40), 25);
  for (int v = 140; v < 220; ++v) {  // a 3-px post below the sign's centre
    points.push_back(test::PinholePoint(219, v, 25));
    points.push_back(test::PinholePoint(221, v, 25));
  }
  std::vector<RangeObject> objects = Cluster(points);
  ASSERT_EQ(objects.size(), 1u);
  EXPECT_EQ(objects[0].rect, cv::Rect(200, 100, 40, 40));
  ClusteringOptions untrimmed;
  untrimmed.min_row_span_fraction = 0;
  objects = Cluster(points, untrimmed);
  ASSERT_EQ(objects.size(), 1u);
  EXPECT_EQ(objects[0].rect, cv::Rect(200, 100, 40, 120));
}

TEST(StopGoClustering, SmallGroupsAreNotObjects) {
  std::vector<FeaturePoint> points;
  AddBlock(points, cv::Rect(100, 100, 30, 30), 20);
  for (int k = 0; k < 5; ++k) points.push_back(test::PinholePoint(400, 300 + k, 20));  // 5 features
  ClusteringResult r;
  std::vector<RangeObject> objects = Cluster(points, {}, &r);
  EXPECT_EQ(objects.size(), 1u);
  EXPECT_EQ(r.features_dropped, 5);
  ClusteringOptions five;
  five.min_features = 5;
  EXPECT_EQ(Cluster(points, five).size(), 2u);
}

// Wrong matches scattered over the image at the object's disparity stay in
// groups too small to count; the object's rectangle is not stretched.
TEST(StopGoClustering, ScatteredWrongMatchesDoNotStretchTheObject) {
  std::vector<FeaturePoint> points;
  const cv::Rect sign(300, 150, 40, 40);
  AddBlock(points, sign, 25);
  std::mt19937 rng(5);
  std::uniform_int_distribution<int> u(0, 639), v(0, 479), d(23, 27);
  for (int k = 0; k < 400; ++k) {
    const int uu = u(rng), vv = v(rng);
    if (sign.contains({uu, vv})) continue;
    points.push_back(test::PinholePoint(uu, vv, d(rng)));
  }
  const std::vector<RangeObject> objects = Cluster(points);
  ASSERT_FALSE(objects.empty());
  const auto on_sign = std::find_if(objects.begin(), objects.end(),
                                    [&](const RangeObject& o) { return (o.rect & sign).area() > 0; });
  ASSERT_NE(on_sign, objects.end());
  EXPECT_LE(on_sign->rect.width, sign.width + 6);
  EXPECT_LE(on_sign->rect.height, sign.height + 6);
  EXPECT_NEAR(on_sign->mean_disparity_px, 25.0, 0.2);
}

TEST(StopGoClustering, DefaultsForTheImageWidth) {
  const ClusteringOptions small = ClusteringOptions::ForImageWidth(160);
  EXPECT_EQ(small.min_features, 4);
  EXPECT_EQ(small.min_link_gap_px, 1);
  for (int width : {320, 640, 1280}) {
    const ClusteringOptions o = ClusteringOptions::ForImageWidth(width);
    EXPECT_EQ(o.min_features, ClusteringOptions{}.min_features) << width;
    EXPECT_EQ(o.min_link_gap_px, ClusteringOptions{}.min_link_gap_px) << width;
  }
}

TEST(StopGoClustering, RejectsBadInput) {
  ClusteringOptions o;
  EXPECT_EQ(o.Check(), "");
  o.disparity_bin_px = 0;
  EXPECT_THAT(o.Check(), ::testing::HasSubstr("disparity_bin_px"));
  o = {};
  o.min_row_span_fraction = 1.5;
  EXPECT_THAT(o.Check(), ::testing::HasSubstr("min_row_span_fraction"));
  std::vector<RangeObject> objects;
  ClusteringWorkspace ws;
  std::vector<FeaturePoint> points = {test::PinholePoint(10, 10, 5)};
  EXPECT_THROW(ClusterByRange(points, kImage, 0.0, {}, objects, ws), std::invalid_argument);
  EXPECT_THROW(ClusterByRange(points, cv::Size(10, 10), kBaseline, {}, objects, ws), std::invalid_argument);
  EXPECT_NO_THROW(ClusterByRange({}, kImage, kBaseline, {}, objects, ws));
  EXPECT_TRUE(objects.empty());
}

}  // namespace
}  // namespace raven::stopgo
