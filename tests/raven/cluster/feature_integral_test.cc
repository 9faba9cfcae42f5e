#include "raven/cluster/feature_integral.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <random>
#include <stdexcept>

#include "cluster_matchers.h"

namespace raven {
namespace {

using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

std::vector<cv::Point> RandomDistinctPoints(cv::Size size, double density, std::mt19937& rng) {
  std::bernoulli_distribution on(density);
  std::vector<cv::Point> points;
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x)
      if (on(rng)) points.emplace_back(x, y);
  std::shuffle(points.begin(), points.end(), rng);  // the table must not need row-major order
  return points;
}

// Any rect, including ones partly or wholly outside the image and empty ones.
cv::Rect RandomRect(cv::Size size, std::mt19937& rng) {
  std::uniform_int_distribution<int> x(-3, size.width + 2), y(-3, size.height + 2);
  std::uniform_int_distribution<int> w(0, size.width + 4), h(0, size.height + 4);
  return {x(rng), y(rng), w(rng), h(rng)};
}

// Awkward sizes: one pixel, one row, one column, odd, and the thesis's size
// plus one. Densities from nearly empty to nearly full.
TEST(FeatureIntegral, CountAndBoundingBoxEqualTheReferenceOnRandomSets) {
  std::mt19937 rng(20240601);
  int checked_nonempty_boxes = 0;
  for (const cv::Size size :
       {cv::Size(1, 1), cv::Size(1, 17), cv::Size(23, 1), cv::Size(37, 23), cv::Size(161, 121)}) {
    for (const double density : {0.01, 0.2, 0.9}) {
      const std::vector<cv::Point> points = RandomDistinctPoints(size, density, rng);
      FeatureIntegral integral;
      integral.Build(points, size);
      ASSERT_EQ(integral.image_size(), size);
      const cv::Rect image(0, 0, size.width, size.height);
      EXPECT_EQ(integral.Count(image), static_cast<int>(points.size()));
      for (int trial = 0; trial < 300; ++trial) {
        const cv::Rect rect = RandomRect(size, rng);
        const cv::Rect clipped = rect & image;
        ASSERT_EQ(integral.Count(rect), CountFeaturesReference(points, clipped))
            << "size " << size << " rect " << testing::RectString(rect);
        const cv::Rect box = integral.BoundingBox(rect);
        ASSERT_EQ(box, BoundingBoxReference(points, clipped))
            << "size " << size << " rect " << testing::RectString(rect);
        checked_nonempty_boxes += box.area() > 0 ? 1 : 0;
      }
    }
  }
  EXPECT_GT(checked_nonempty_boxes, 1000);  // the comparison was not vacuous
}

TEST(FeatureIntegral, HandMadeCounts) {
  // Three features; the table entry (y, x) counts rows < y and columns < x.
  const std::vector<cv::Point> points{{1, 1}, {3, 1}, {2, 4}};
  FeatureIntegral integral;
  integral.Build(points, cv::Size(5, 6));
  EXPECT_EQ(integral.Count(cv::Rect(0, 0, 5, 6)), 3);
  EXPECT_EQ(integral.Count(cv::Rect(1, 1, 3, 1)), 2);    // row 1, columns 1..3
  EXPECT_EQ(integral.Count(cv::Rect(2, 1, 1, 1)), 0);    // between them
  EXPECT_EQ(integral.Count(cv::Rect(2, 2, 10, 10)), 1);  // clipped to the image
  EXPECT_EQ(integral.Count(cv::Rect(-5, -5, 3, 3)), 0);  // outside
  EXPECT_EQ(integral.Count(cv::Rect(1, 1, 0, 3)), 0);    // empty
  EXPECT_EQ(integral.table().at<int>(2, 4), 2);          // rows 0-1, columns 0-3
  EXPECT_EQ(integral.BoundingBox(cv::Rect(0, 0, 5, 6)), cv::Rect(1, 1, 3, 4));
  EXPECT_EQ(integral.BoundingBox(cv::Rect(2, 0, 3, 6)), cv::Rect(2, 1, 2, 4));
  EXPECT_EQ(integral.BoundingBox(cv::Rect(0, 2, 2, 2)), cv::Rect());
}

TEST(FeatureIntegral, RejectsPointsOutsideTheImageAndDuplicates) {
  FeatureIntegral integral;
  EXPECT_THAT(
      [&] {
        integral.Build({{0, 0}, {5, 2}}, cv::Size(5, 6));
      },
      ThrowsMessage<std::invalid_argument>(
          HasSubstr("feature point 1 (5, 2) is outside the 5x6 image")));
  EXPECT_THAT(
      [&] {
        integral.Build({{0, -1}}, cv::Size(5, 6));
      },
      ThrowsMessage<std::invalid_argument>(HasSubstr("(0, -1) is outside")));
  EXPECT_THAT(
      [&] {
        integral.Build({{1, 2}, {3, 3}, {1, 2}}, cv::Size(5, 6));
      },
      ThrowsMessage<std::invalid_argument>(HasSubstr("feature point 2 (1, 2) is listed twice")));
  EXPECT_THAT([&] { integral.Build({}, cv::Size(0, 6)); },
              ThrowsMessage<std::invalid_argument>(HasSubstr("empty image size 0x6")));
}

TEST(FeatureIntegral, RebuildAtTheSameSizeReusesTheBuffers) {
  std::mt19937 rng(7);
  const cv::Size size(160, 120);
  FeatureIntegral integral;
  integral.Build(RandomDistinctPoints(size, 0.05, rng), size);
  const uchar* mask_data = integral.mask().data;
  const uchar* table_data = integral.table().data;
  const std::vector<cv::Point> second = RandomDistinctPoints(size, 0.1, rng);
  integral.Build(second, size);
  EXPECT_EQ(integral.mask().data, mask_data);
  EXPECT_EQ(integral.table().data, table_data);
  EXPECT_EQ(integral.Count(cv::Rect(0, 0, 160, 120)), static_cast<int>(second.size()));
}

}  // namespace
}  // namespace raven
