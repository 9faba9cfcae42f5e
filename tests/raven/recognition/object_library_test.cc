// The object library: threshold choice by leave-one-out (thesis 4.6:
// "chosen ... to minimize the number of mistakes"), building from labelled
// images and from DIR/<label>/*.png, and the level distance.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "raven/recognition/object_library.h"
#include "raven/recognition/object_recognizer.h"
#include "recognition_test_util.h"
#include "../testing/temp_dir.h"

namespace raven::recognition {
namespace {

using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

constexpr double kInf = std::numeric_limits<double>::infinity();

TEST(ChooseThreshold, SeparableSamplesGetTheMiddleOfTheGap) {
  const ThresholdChoice c = ChooseThreshold({0.1, 0.2, 0.3}, {0.5, 0.6}, 0.5);
  EXPECT_DOUBLE_EQ(c.threshold, 0.4);
  EXPECT_EQ(c.misses, 0);
  EXPECT_EQ(c.false_alarms, 0);
  EXPECT_DOUBLE_EQ(ChooseThreshold({0.1, 0.2, 0.3}, {0.5, 0.6}, 0.0).threshold, 0.3);
  EXPECT_DOUBLE_EQ(ChooseThreshold({0.1, 0.2, 0.3}, {0.5, 0.6}, 1.0).threshold, 0.5);
}

TEST(ChooseThreshold, OverlapGivesTheFewestMistakes) {
  // Accepting up to 0.2, 0.3 or 0.45 all cost two mistakes; the widest
  // gap (0.3 .. 0.4) wins.
  const ThresholdChoice c = ChooseThreshold({0.1, 0.2, 0.3, 0.45}, {0.25, 0.4, 0.5}, 0.5);
  EXPECT_EQ(c.misses + c.false_alarms, 2);
  EXPECT_DOUBLE_EQ(c.threshold, 0.35);
  const ThresholdChoice d = ChooseThreshold({0.1, 0.2, 0.3}, {0.25, 0.6, 0.7}, 0.5);
  EXPECT_EQ(d.misses + d.false_alarms, 1);
  EXPECT_GE(d.threshold, 0.3);
  EXPECT_LT(d.threshold, 0.6);
}

TEST(ChooseThreshold, InfinitePositivesAreAlwaysMissedAndNoNegativesLeavesHeadroom) {
  const ThresholdChoice c = ChooseThreshold({0.1, 0.2, kInf}, {}, 0.5);
  EXPECT_EQ(c.misses, 1);
  EXPECT_EQ(c.false_alarms, 0);
  EXPECT_DOUBLE_EQ(c.threshold, 0.2 * 1.5);
  const ThresholdChoice none = ChooseThreshold({}, {0.3, 0.4}, 0.5);
  EXPECT_LT(none.threshold, 0.3);
  EXPECT_GT(none.threshold, 0.0);
  EXPECT_EQ(none.false_alarms, 0);
}

TEST(LevelDistance, IsTheCoverageWeightedMeanDifference) {
  Signature a, b;
  a.aspect = b.aspect = AspectClass::kQuadruple;  // 4 + 16 tiles
  a.planes = b.planes = SignaturePlanes::kGray;
  a.chromaticity = b.chromaticity = false;
  a.values.assign(20, 0.0f);
  b.values.assign(20, 0.0f);
  b.coverage.assign(20, 0.0f);
  a.coverage.assign(20, 1.0f);
  // Level 0: tiles 0..3; differences 0.4 and 0.2 at tiles 0 and 1 with
  // coverage 1 and 0.5, tiles 2 and 3 uncovered.
  b.values[0] = 0.4f;
  b.values[1] = 0.2f;
  b.coverage[0] = 1.0f;
  b.coverage[1] = 0.5f;
  EXPECT_NEAR(LevelDistance(a, b, 0), (0.4 + 0.5 * 0.2) / 1.5, 1e-7);
  // Level 1 has no coverage at all: the plain mean.
  b.values[4] = 0.8f;
  EXPECT_NEAR(LevelDistance(a, b, 1), 0.8 / 16, 1e-7);
  EXPECT_THROW(LevelDistance(a, b, 2), std::invalid_argument);
  a.aspect = AspectClass::kSquare;
  EXPECT_THROW(LevelDistance(a, b, 0), std::invalid_argument);
}

TEST(BuildLibrary, SeparatesClearlyDifferentShapesAndRecognisesNewInstances) {
  const ObjectLibrary lib = BuildLibrary(testing::ShapeViews(6));
  EXPECT_EQ(lib.Check(), "");
  EXPECT_EQ(lib.labels, testing::ShapeLabels());
  EXPECT_EQ(lib.views.size(), 18u);
  for (size_t t = 0; t < lib.labels.size(); ++t) {
    EXPECT_EQ(lib.training[t].views, 6);
    EXPECT_EQ(lib.training[t].single_false_alarms, 0) << lib.labels[t];
    // Per-scale training only accepts changes that reduce mistakes.
    EXPECT_LE(lib.training[t].per_scale_misses + lib.training[t].per_scale_false_alarms,
              lib.training[t].single_misses + lib.training[t].single_false_alarms);
  }
  for (const ThresholdMode mode : {ThresholdMode::kSingle, ThresholdMode::kPerScale}) {
    RecognizerOptions options;
    options.mode = mode;
    ObjectRecognizer recognizer(lib, options);
    Recognition r;
    // New instances: sizes between the views', new noise.
    for (const std::string& label : testing::ShapeLabels())
      for (int size : {9, 13, 17}) {
        const cv::Mat image = testing::DrawShape(label, size, 1000 + size);
        recognizer.Recognize(image, cv::Rect(0, 0, size, size), r);
        EXPECT_EQ(r.status, RecognitionStatus::kMatched) << label << " " << size;
        EXPECT_EQ(r.label, label) << label << " " << size;
        EXPECT_GT(r.score, 0.0);
        EXPECT_LE(r.score, 1.0);
      }
    // Not in the library: a flat grey window has no structure at all.
    const cv::Mat flat = testing::DrawShape("flat", 12, 5);
    recognizer.Recognize(flat, cv::Rect(0, 0, 12, 12), r);
    EXPECT_EQ(r.label_index, -1) << ThresholdModeName(mode);
    EXPECT_EQ(r.LabelOrNull(), std::nullopt);
  }
}

TEST(BuildLibrary, AlphaWeightsTheSubImagesAndIsNotComposited) {
  std::vector<LabelledImage> images = testing::ShapeViews(3);
  for (LabelledImage& im : images) {
    cv::Mat bgra;
    cv::cvtColor(im.image, bgra, cv::COLOR_BGR2BGRA);
    // Only the left half is the object.
    for (int y = 0; y < bgra.rows; ++y)
      for (int x = 0; x < bgra.cols; ++x) bgra.at<cv::Vec4b>(y, x)[3] = x < bgra.cols / 2 ? 255 : 0;
    im.image = bgra;
  }
  const ObjectLibrary lib = BuildLibrary(images);
  for (const LibraryView& v : lib.views) {
    EXPECT_GT(v.signature.coverage[1], 0.9f);  // 8x8 top-left
    EXPECT_LT(v.signature.coverage[2], 0.1f);  // 8x8 top-right
  }
  // The colour is used as stored: same values as without alpha.
  const ObjectLibrary plain = BuildLibrary(testing::ShapeViews(3));
  EXPECT_EQ(lib.views[0].signature.values, plain.views[0].signature.values);
}

TEST(BuildLibrary, RejectsBadInputNamingTheImage) {
  std::vector<LabelledImage> images = testing::ShapeViews(2);
  images.pop_back();  // "disc" keeps one view
  EXPECT_THAT([&] { BuildLibrary(images); },
              ThrowsMessage<std::invalid_argument>(HasSubstr("label 'disc': 1 image(s), at least 2")));
  images = testing::ShapeViews(2);
  images[1].image = cv::Mat(5, 5, CV_8UC1, cv::Scalar(0));
  EXPECT_THAT([&] { BuildLibrary(images); }, ThrowsMessage<std::invalid_argument>(HasSubstr("bar/1.png")));
  images = testing::ShapeViews(2);
  images[0].label.clear();
  EXPECT_THROW(BuildLibrary(images), std::invalid_argument);
  EXPECT_THROW(BuildLibrary({}), std::invalid_argument);
  LibraryBuildOptions bad;
  bad.margin_position = 2.0;
  EXPECT_THAT([&] { BuildLibrary(testing::ShapeViews(2), bad); },
              ThrowsMessage<std::invalid_argument>(HasSubstr("margin_position")));
}

TEST(ReadLabelledImages, OneFolderPerLabelSortedAndErrorsNameTheFolder) {
  raven::testing::TempDir dir;
  namespace fs = std::filesystem;
  EXPECT_THAT([&] { ReadLabelledImages(dir.path()); },
              ThrowsMessage<std::runtime_error>(HasSubstr("no label folders")));
  for (const std::string label : {"disc", "bar"}) {
    fs::create_directories(dir.path() / label);
    for (int i = 0; i < 2; ++i)
      cv::imwrite((dir.path() / label / (std::to_string(1 - i) + ".png")).string(), testing::DrawShape(label, 10, i));
  }
  fs::create_directories(dir.path() / ".hidden");
  std::ofstream(dir.path() / "disc" / "notes.txt") << "ignored";
  const std::vector<LabelledImage> images = ReadLabelledImages(dir.path());
  ASSERT_EQ(images.size(), 4u);
  EXPECT_EQ(images[0].label, "bar");
  EXPECT_EQ(images[0].source, "bar/0.png");
  EXPECT_EQ(images[3].source, "disc/1.png");
  EXPECT_EQ(images[0].image.type(), CV_8UC3);

  fs::create_directories(dir.path() / "empty");
  EXPECT_THAT([&] { ReadLabelledImages(dir.path()); },
              ThrowsMessage<std::runtime_error>(HasSubstr("empty: no .png images")));
  fs::remove(dir.path() / "empty");
  std::ofstream(dir.path() / "bar" / "2.png") << "not a png";
  EXPECT_THAT([&] { ReadLabelledImages(dir.path()); },
              ThrowsMessage<std::runtime_error>(HasSubstr("2.png: cannot read the image")));
  EXPECT_THROW(ReadLabelledImages(dir.path() / "missing"), std::runtime_error);
}

TEST(SizeBands, OctavesOfTheEffectiveSize) {
  EXPECT_EQ(SizeBand(1), 0);
  EXPECT_EQ(SizeBand(3), 0);
  EXPECT_EQ(SizeBand(4), 1);
  EXPECT_EQ(SizeBand(7), 1);
  EXPECT_EQ(SizeBand(8), 2);
  EXPECT_EQ(SizeBand(15), 2);
  EXPECT_EQ(SizeBand(16), 3);
  EXPECT_EQ(SizeBand(32), 3);
  EXPECT_EQ(EffectiveSizePx(5, 9), 9);
  EXPECT_EQ(EffectiveSizePx(300, 200), kMaxEffectiveSizePx);
}

}  // namespace
}  // namespace raven::recognition
