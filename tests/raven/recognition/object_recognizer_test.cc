// Coarse-to-fine matching (Figure 3.14): the pruned search gives the same
// answers as the plain definition (every view, every level), prunes
// monotonically, and handles boxes at and beyond the image edge.
#include <cmath>
#include <limits>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "raven/recognition/object_recognizer.h"
#include "recognition_test_util.h"

namespace raven::recognition {
namespace {

const ObjectLibrary& Library() {
  static const ObjectLibrary lib = BuildLibrary(testing::ShapeViews(6));
  return lib;
}

// The definition: per label, min over its views of the same class and size
// of max over levels of LevelDistance / threshold.
std::vector<double> BruteForceMargins(const ObjectLibrary& lib, const Signature& s, int size_px,
                                      ThresholdMode mode) {
  std::vector<double> m(lib.labels.size(), std::numeric_limits<double>::infinity());
  const SignatureLayout& layout = LayoutFor(s.aspect);
  for (const LibraryView& v : lib.views) {
    if (v.signature.aspect != s.aspect) continue;
    if (!(v.size_px <= size_px * lib.size_tolerance + 1e-9 && size_px <= v.size_px * lib.size_tolerance + 1e-9))
      continue;
    double worst = 0.0;
    for (size_t l = 0; l < layout.levels.size(); ++l)
      worst = std::max(worst, LevelDistance(s, v.signature, static_cast<int>(l), lib.chromaticity_weight) /
                                  lib.thresholds[v.label].At(mode, SizeBand(size_px), layout.levels[l].scale));
    m[v.label] = std::min(m[v.label], worst);
  }
  return m;
}

TEST(ObjectRecognizer, MarginsAndDecisionsMatchTheDefinition) {
  for (const ThresholdMode mode : {ThresholdMode::kSingle, ThresholdMode::kPerScale}) {
    RecognizerOptions options;
    options.mode = mode;
    ObjectRecognizer recognizer(Library(), options);
    SignatureWorkspace ws;
    Signature s;
    LabelMargins margins;
    Recognition r;
    for (const std::string label : {"bar", "checker", "disc", "flat"})
      for (int size : {8, 11, 14, 19}) {
        const cv::Mat image = testing::DrawShape(label, size, 300 + size);
        const cv::Rect box(0, 0, size, size);
        ComputeSignature(image, box, Library().signature, ws, s);
        const std::vector<double> expected = BruteForceMargins(Library(), s, size, mode);
        recognizer.Margins(image, box, margins);
        ASSERT_EQ(margins.margin.size(), expected.size());
        for (size_t t = 0; t < expected.size(); ++t) {
          if (std::isinf(expected[t])) {
            EXPECT_TRUE(std::isinf(margins.margin[t]));
          } else {
            EXPECT_NEAR(margins.margin[t], expected[t], 1e-4 * (1 + expected[t])) << label << size;
          }
        }
        // Accepted by some label iff its margin is <= 1 (pruning loses nothing).
        recognizer.Recognize(image, box, r);
        const bool any = *std::min_element(expected.begin(), expected.end()) <= 1.0 - 1e-4;
        const bool none = *std::min_element(expected.begin(), expected.end()) > 1.0 + 1e-4;
        if (any) {
          EXPECT_GE(r.label_index, 0) << label << size;
        }
        if (none) {
          EXPECT_EQ(r.label_index, -1) << label << size;
        }
        if (r.label_index >= 0) {
          EXPECT_LE(expected[r.label_index], 1.0 + 1e-4);
        }
      }
  }
}

TEST(ObjectRecognizer, EveryViewRecognisesItselfWithFullScore) {
  ObjectRecognizer recognizer(Library());
  Recognition r;
  const std::vector<LabelledImage> views = testing::ShapeViews(6);
  for (const LabelledImage& v : views) {
    recognizer.Recognize(v.image, cv::Rect(0, 0, v.image.cols, v.image.rows), r);
    EXPECT_EQ(r.label, v.label) << v.source;
    // Its own view is at distance 0 on every level; the best view's mean
    // distance/threshold is therefore 0 and the score 1.
    EXPECT_NEAR(r.score, 1.0, 1e-6) << v.source;
  }
}

TEST(ObjectRecognizer, PrunesCoarseToFine) {
  ObjectRecognizer recognizer(Library());
  Recognition r;
  const cv::Mat image = testing::DrawShape("checker", 12, 9);
  recognizer.Recognize(image, cv::Rect(0, 0, 12, 12), r);
  EXPECT_EQ(r.aspect, AspectClass::kSquare);
  EXPECT_GT(r.candidates, 0);
  EXPECT_LE(r.survivors[0], r.candidates);
  for (int l = 1; l < kNumScales; ++l) EXPECT_LE(r.survivors[l], r.survivors[l - 1]);
  EXPECT_GT(r.survivors[3], 0);
  // Only views of a similar size are candidates: 12 px against views of
  // 8..18 px within a factor 1.5 -> 8 .. 18.
  int in_range = 0;
  for (const LibraryView& v : Library().views) in_range += v.size_px >= 8 && v.size_px <= 18;
  EXPECT_EQ(r.candidates, in_range);
}

TEST(ObjectRecognizer, ThresholdScaleTradesMissesForFalseAlarms) {
  const cv::Mat flat = testing::DrawShape("flat", 12, 5);
  RecognizerOptions loose;
  loose.threshold_scale = 100.0;
  ObjectRecognizer accept_all(Library(), loose);
  Recognition r;
  accept_all.Recognize(flat, cv::Rect(0, 0, 12, 12), r);
  EXPECT_GE(r.label_index, 0);
  RecognizerOptions tight;
  tight.threshold_scale = 1e-3;
  ObjectRecognizer reject_all(Library(), tight);
  const cv::Mat disc = testing::DrawShape("disc", 12, 6);
  reject_all.Recognize(disc, cv::Rect(0, 0, 12, 12), r);
  EXPECT_EQ(r.status, RecognitionStatus::kNoMatch);
  RecognizerOptions bad;
  bad.threshold_scale = 0.0;
  EXPECT_THROW(ObjectRecognizer(Library(), bad), std::invalid_argument);
}

TEST(ObjectRecognizer, BoxesAreClippedToTheImage) {
  ObjectRecognizer recognizer(Library());
  Recognition r;
  cv::Mat canvas(40, 40, CV_8UC3, cv::Scalar(128, 128, 128));
  testing::DrawShape("disc", 12, 3).copyTo(canvas(cv::Rect(28, 28, 12, 12)));
  recognizer.Recognize(canvas, cv::Rect(28, 28, 20, 20), r);  // runs off the corner
  EXPECT_EQ(r.label, "disc");
  recognizer.Recognize(canvas, cv::Rect(50, 50, 5, 5), r);
  EXPECT_EQ(r.status, RecognitionStatus::kEmptyBox);
  EXPECT_EQ(r.label_index, -1);
  const cv::Mat gray(10, 10, CV_8UC1, cv::Scalar(0));
  EXPECT_THROW(recognizer.Recognize(gray, cv::Rect(0, 0, 5, 5), r), std::invalid_argument);
}

TEST(ObjectRecognizer, NoViewsOfTheClassMeansNoTemplates) {
  ObjectRecognizer recognizer(Library());  // square views only
  Recognition r;
  const cv::Mat wide(10, 40, CV_8UC3, cv::Scalar(10, 200, 30));
  recognizer.Recognize(wide, cv::Rect(0, 0, 40, 10), r);
  EXPECT_EQ(r.aspect, AspectClass::kQuadruple);
  EXPECT_EQ(r.status, RecognitionStatus::kNoTemplates);
  EXPECT_EQ(r.candidates, 0);
}

TEST(ObjectRecognizer, RefusesAnInconsistentLibrary) {
  ObjectLibrary lib = Library();
  lib.views[0].signature.values.pop_back();
  EXPECT_THAT([&] { ObjectRecognizer r(lib); },
              ::testing::ThrowsMessage<std::invalid_argument>(::testing::HasSubstr("views[0].signature.values")));
}

}  // namespace
}  // namespace raven::recognition
