// Recognition accuracy on generated sign images, thesis 4.6 style: the
// default library (build/signs.ravenlib, generated at build time from the
// simulator's drawings) against the five library signs and four distractors
// at 10, 25 and 50 m through the raven optics, with +-10 deg rotation,
// +-30 % illumination, sensor noise and blur (recognition_eval.h).
//
// The goals are: no false alarms and no misses at 10 and 25 m, at
// most one miss per sign at 50 m, distractors rejected in >= 95 % of cases.
// Through the raven camera (160x120, the thesis's frame size) a 0.75 m sign
// is 12, 5 and 2.3 pixels across at 10, 25 and 50 m, and at 5 px and below
// the five library signs and the four distractors are mostly a coloured
// blob (no-parking and school signs look like stop/yield and crosswalk).
// Measured with 20 images per sign and distance (`raven library eval`,
// README): 4 / 100 misses and no false alarms at 10 m, 20 / 100 misses and
// 23 false alarms at 25 m, 50 / 100 misses at 50 m, 82.5 % of distractors
// rejected -- the first goal is met only at 10 m (false alarms), the others
// are missed, and the NCC baseline does no better at 25 and 50 m. The bounds
// below are therefore the measured figures (10 images per sign here) with a
// small margin: regression guards, not the goals. Goals that are met are
// asserted as goals.
#include <filesystem>
#include <iostream>

#include <gtest/gtest.h>

#include "raven/recognition/library_file.h"
#include "raven/recognition/recognition_eval.h"

namespace raven::recognition {
namespace {

const std::string kLibrary = RAVEN_BINARY_DIR "/signs.ravenlib";

const RecognitionEvalReport& Report() {
  static const RecognitionEvalReport report = [] {
    // A missing library is a failure, not a skip: it is built with the
    // project (target raven_sign_library).
    if (!std::filesystem::exists(kLibrary))
      throw std::runtime_error(kLibrary + " is missing: build the raven_sign_library target");
    const ObjectLibrary lib = ReadLibraryFile(kLibrary);
    RecognitionEvalOptions options;
    options.images_per_sign = 10;  // 270 test images: fast enough for the suite, also under ASan
    options.baseline = false;      // the NCC baseline's training takes seconds: `raven library eval`
    return EvaluateSignRecognition(options, &lib);
  }();
  return report;
}

// The thesis's recommendation (5.2) measured against its own method (4.6):
// thresholds per frequency scale make fewer mistakes in total.
void ExpectPerScaleBeatsOneThresholdPerSign(const RecognitionEvalReport& report) {
  SCOPED_TRACE("per-scale against single thresholds");
  const MethodReport* per_scale = report.Find("nf-per-scale");
  const MethodReport* single = report.Find("nf-single");
  ASSERT_NE(per_scale, nullptr);
  ASSERT_NE(single, nullptr);
  const auto mistakes = [](const MethodReport& m) {
    int n = 0;
    for (double d : {10.0, 25.0, 50.0}) n += m.Misses(d) + m.FalseAlarms(d);
    return n;
  };
  EXPECT_LT(mistakes(*per_scale), mistakes(*single));
  // Measured: one threshold per sign misses 9 / 50 at 10 m.
  EXPECT_EQ(single->FalseAlarms(10), 0);
  EXPECT_LE(single->Misses(10), 12);
}

// The curves of Figures 4.32-4.36: false alarms rise and misses fall with
// the threshold, and the trained threshold sits where the test images agree
// it should within a factor of two.
void ExpectMonotoneThresholdCharacteristics(const RecognitionEvalReport& report) {
  SCOPED_TRACE("threshold characteristics");
  int curves = 0;
  for (const ThresholdCurve& c : report.curves) {
    ++curves;
    ASSERT_GT(c.points.size(), 10u);
    for (size_t i = 1; i < c.points.size(); ++i) {
      EXPECT_GE(c.points[i].false_alarms, c.points[i - 1].false_alarms) << c.label << " " << c.method;
      EXPECT_LE(c.points[i].misses, c.points[i - 1].misses) << c.label << " " << c.method;
    }
    EXPECT_EQ(c.points.front().false_alarms, 0);
    EXPECT_GT(c.best_threshold, 0.5 * c.chosen) << c.label << " " << c.method;
    EXPECT_LT(c.best_threshold, 2.0 * c.chosen) << c.label << " " << c.method;
  }
  EXPECT_EQ(curves, 10);  // five signs, two modes
}

// One test (one process under CTest): rendering and scoring the 270 images
// is the cost, so it is paid once for all the checks.
TEST(SignRecognitionAccuracy, MeasuredBoundsAndThresholdCharacteristics) {
  const RecognitionEvalReport& report = Report();
  std::cout << MarkdownTable(report);
  const MethodReport* m = report.Find("nf-per-scale");
  ASSERT_NE(m, nullptr);
  // Goal met: no false alarms at 10 m.
  EXPECT_EQ(m->FalseAlarms(10), 0);
  // Measured 2 / 50 (goal 0).
  EXPECT_LE(m->Misses(10), 4);
  // Measured 7 / 50 misses and 14 false alarms (goal 0 and 0).
  EXPECT_LE(m->Misses(25), 10);
  EXPECT_LE(m->FalseAlarms(25), 18);
  // Measured 22 / 50 (goal: at most 1 per sign, 5).
  EXPECT_LE(m->Misses(50), 27);
  // Measured 96 / 120 = 80 % (goal 95 %).
  EXPECT_GE(m->DistractorsRejected(), 90);
  EXPECT_EQ(m->DistractorImages(), 120);

  ExpectPerScaleBeatsOneThresholdPerSign(report);
  ExpectMonotoneThresholdCharacteristics(report);
}

// The goals, through the simulator's hd camera (1280x720, 60x36
// deg), where a sign is 83, 33 and 17 px across at 10, 25 and 50 m: the
// library build/signs-hd.ravenlib is the default views rendered through
// that camera (raven_make_sign_library --camera hd). Measured with 20
// images per sign: no miss and no false alarm at any distance, every
// distractor rejected (README).
TEST(SignRecognitionAccuracy, HdCameraMeetsTheGoals) {
#ifndef RAVEN_HD_SIGN_LIBRARY_BUILT
  GTEST_SKIP() << "signs-hd.ravenlib is not generated in sanitizer builds (release checks the goals)";
#else
  const std::string path = RAVEN_BINARY_DIR "/signs-hd.ravenlib";
  ASSERT_TRUE(std::filesystem::exists(path)) << path << " is missing: build the raven_sign_library target";
  const ObjectLibrary lib = ReadLibraryFile(path);
  RecognitionEvalOptions options;
  options.images_per_sign = 6;  // 162 test images at hd: a few seconds
  options.baseline = false;
  options.camera = *SignCameraByName("hd");
  const RecognitionEvalReport report = EvaluateSignRecognition(options, &lib);
  std::cout << MarkdownTable(report);
  const MethodReport* m = report.Find("nf-per-scale");
  ASSERT_NE(m, nullptr);
  for (double d : {10.0, 25.0}) {
    EXPECT_EQ(m->Misses(d), 0) << d << " m";
    EXPECT_EQ(m->FalseAlarms(d), 0) << d << " m";
  }
  EXPECT_LE(m->MaxMissesPerSign(50), 1);
  EXPECT_EQ(m->FalseAlarms(50), 0);
  EXPECT_EQ(m->DistractorImages(), 72);
  EXPECT_GE(m->DistractorsRejected(), 0.95 * m->DistractorImages());
#endif
}

}  // namespace
}  // namespace raven::recognition
