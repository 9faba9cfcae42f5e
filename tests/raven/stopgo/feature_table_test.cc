// The feature table of Figure A.2: row -> class -> column-sorted pixels.
#include "raven/stopgo/feature_table.h"

#include <map>
#include <tuple>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "raven/features/contrast_features.h"
#include "stopgo_test_util.h"

namespace raven::stopgo {
namespace {

using test::HandFeature;
using test::kEdgeClass;
using test::kMirrorClass;

TEST(FeatureTable, SlotsCoverTheValidClasses) {
  int slots = 0;
  for (int c = 0; c < kNumContrastClasses; ++c) {
    if (IsValidContrastClass(c)) {
      EXPECT_EQ(ClassOfSlot(ValidClassSlot(c)), c);
      EXPECT_EQ(ValidClassSlot(c), slots) << "slots follow the class order";
      ++slots;
    } else {
      EXPECT_EQ(ValidClassSlot(c), kNoSlot) << c;
    }
  }
  EXPECT_EQ(slots, kClassSlots);
  EXPECT_EQ(ValidClassSlot(kNoFeature), kNoSlot);
  EXPECT_EQ(ValidClassSlot(-1), kNoSlot);
}

TEST(FeatureTable, ListsAreByRowThenClassThenColumn) {
  const cv::Size size(20, 4);
  const FeatureTable t = test::MakeTable(size, {{1, 9, kEdgeClass},
                                               {1, 3, kMirrorClass},
                                               {1, 5, kEdgeClass},
                                               {3, 2, kEdgeClass},
                                               {1, 17, kEdgeClass},
                                               {1, 4, kHomogeneousClass}});  // invalid: skipped
  EXPECT_EQ(t.rows(), 4);
  EXPECT_EQ(t.cols(), 20);
  EXPECT_EQ(t.size(), 5);
  EXPECT_EQ(t.skipped(), 1);
  const std::span<const FeaturePixel> edge = t.List(1, ValidClassSlot(kEdgeClass));
  ASSERT_EQ(edge.size(), 3u);
  EXPECT_EQ(edge[0].column, 5);
  EXPECT_EQ(edge[1].column, 9);
  EXPECT_EQ(edge[2].column, 17);
  for (const FeaturePixel& p : edge) {
    EXPECT_EQ(p.row, 1);
    EXPECT_EQ(p.contrast_class, kEdgeClass);
  }
  const std::span<const FeaturePixel> mirror = t.List(1, ValidClassSlot(kMirrorClass));
  ASSERT_EQ(mirror.size(), 1u);
  EXPECT_EQ(mirror[0].column, 3);
  EXPECT_EQ(t.List(3, ValidClassSlot(kEdgeClass)).size(), 1u);
  EXPECT_TRUE(t.List(0, ValidClassSlot(kEdgeClass)).empty());
  EXPECT_TRUE(t.List(2, ValidClassSlot(kEdgeClass)).empty());
  EXPECT_EQ(t.RowEnd(1) - t.RowBegin(1), 4);
  EXPECT_EQ(t.RowBegin(0), 0);
  EXPECT_EQ(t.RowEnd(3), t.size());
}

// Built from a real extraction: every feature pixel lands exactly once, in
// the list of its own class and row, and every list is column-sorted.
TEST(FeatureTable, HoldsEveryExtractedFeatureOnce) {
  cv::Mat image(48, 80, CV_8UC3);
  cv::RNG rng(3);
  rng.fill(image, cv::RNG::UNIFORM, 0, 256);
  cv::GaussianBlur(image, image, cv::Size(0, 0), 1.0);
  for (ContrastScheme scheme : {ContrastScheme::kFullContrast, ContrastScheme::kColourContrast}) {
    ContrastOptions options;
    options.scheme = scheme;
    FeatureSet features;
    ContrastWorkspace ws;
    ExtractContrastFeatures(image, options, features, ws);
    ASSERT_GT(features.points.size(), 100u);
    FeatureTable t;
    t.Build(features);
    EXPECT_EQ(t.size(), static_cast<int>(features.points.size()));
    EXPECT_EQ(t.skipped(), 0);
    std::map<std::pair<int, int>, int> seen;
    for (int row = 0; row < t.rows(); ++row) {
      for (int slot = 0; slot < kClassSlots; ++slot) {
        int previous = -1;
        for (const FeaturePixel& p : t.List(row, slot)) {
          EXPECT_EQ(p.row, row);
          EXPECT_EQ(p.contrast_class, ClassOfSlot(slot));
          EXPECT_EQ(p.contrast_class, features.classes.at<uint8_t>(p.row, p.column));
          EXPECT_GT(p.column, previous);
          previous = p.column;
          ++seen[{p.row, p.column}];
        }
      }
    }
    EXPECT_EQ(seen.size(), features.points.size());
    for (const cv::Point& p : features.points) EXPECT_EQ((seen[{p.y, p.x}]), 1);
  }
}

TEST(FeatureTable, RebuildsForANewFrame) {
  FeatureTable t;
  t.Build(test::MakeFeatureSet({10, 3}, {{0, 1, kEdgeClass}, {2, 5, kEdgeClass}}));
  EXPECT_EQ(t.size(), 2);
  t.Build(test::MakeFeatureSet({10, 3}, {{1, 4, kMirrorClass}}));
  EXPECT_EQ(t.size(), 1);
  EXPECT_TRUE(t.List(0, ValidClassSlot(kEdgeClass)).empty());
  ASSERT_EQ(t.List(1, ValidClassSlot(kMirrorClass)).size(), 1u);
  t.Build(test::MakeFeatureSet({6, 5}, {}));  // another size
  EXPECT_EQ(t.rows(), 5);
  EXPECT_EQ(t.size(), 0);
  EXPECT_EQ(t.RowEnd(4), 0);
}

TEST(FeatureTable, RejectsMalformedFeatureSets) {
  FeatureTable t;
  FeatureSet wrong_type;
  wrong_type.classes = cv::Mat(4, 4, CV_16UC1, cv::Scalar(0));
  EXPECT_THROW(t.Build(wrong_type), std::invalid_argument);
  FeatureSet outside = test::MakeFeatureSet({4, 4}, {});
  outside.points.emplace_back(4, 0);
  EXPECT_THROW(t.Build(outside), std::invalid_argument);
  FeatureSet unordered = test::MakeFeatureSet({8, 4}, {{1, 2, kEdgeClass}, {1, 5, kEdgeClass}});
  std::swap(unordered.points[0], unordered.points[1]);
  EXPECT_THROW(t.Build(unordered), std::invalid_argument);
}

}  // namespace
}  // namespace raven::stopgo
