#include "raven/eval/evaluate.h"

#include <cmath>
#include <stdexcept>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "eval_test_util.h"

namespace raven::eval {
namespace {

using testing::AsDetection;
using testing::AsDetections;
using testing::StandardDrive;
using ::testing::HasSubstr;

double Norm(const std::array<double, 3>& p) { return std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]); }

const TargetResult& Target(const EvalReport& r, const std::string& id) {
  for (const TargetResult& t : r.targets)
    if (t.id == id) return t;
  throw std::runtime_error("no target " + id);
}

// The truth object with this id in this truth frame.
const TruthObject& TruthOf(const std::vector<TruthFrame>& truth, int64_t frame, const std::string& id) {
  for (const TruthFrame& f : truth)
    if (f.frame == frame)
      for (const TruthObject& o : f.objects)
        if (o.id == id) return o;
  throw std::runtime_error("no truth " + id);
}

TEST(EvalStandardDriveTest, FixtureBoxesNeverOverlap) {
  // The tests below count on it (a window on one object is on no other).
  for (const TruthFrame& f : StandardDrive())
    for (size_t i = 0; i < f.objects.size(); ++i)
      for (size_t j = 0; j < f.objects.size(); ++j) {
        if (i == j) continue;
        ASSERT_EQ(ContainedFraction(f.objects[i].bbox, f.objects[j].bbox, 1.0), 0.0)
            << "frame " << f.frame << ": " << f.objects[i].id << " on " << f.objects[j].id;
      }
}

TEST(EvaluateTest, TruthAgainstItselfIsPerfect) {
  const std::vector<TruthFrame> truth = StandardDrive();
  const EvalReport r = Evaluate(truth, AsDetections(truth), EvalOptions{});

  ASSERT_EQ(r.targets.size(), 3u);  // the tree is clutter
  EXPECT_EQ(r.targets[0].id, "stop-1");
  EXPECT_EQ(r.targets[1].id, "vehicle-1");
  EXPECT_EQ(r.targets[2].id, "yield-1");
  EXPECT_EQ(r.targets[2].frames.size(), 23u);
  EXPECT_EQ(r.targets[2].frames.front().frame, 8);
  for (const TargetResult& t : r.targets) {
    SCOPED_TRACE(t.id);
    EXPECT_DOUBLE_EQ(t.summary.confidence, 1.0);
    EXPECT_EQ(t.summary.frames_detected, t.frames.size());
    EXPECT_EQ(t.summary.frames_selected, t.frames.size());
    for (const TargetFrame& f : t.frames) {
      EXPECT_TRUE(f.detected);
      EXPECT_EQ(f.detections_on, 1);
      EXPECT_DOUBLE_EQ(f.confidence, 1.0);
      ASSERT_TRUE(f.normalized_distance.has_value());
      for (int k = 0; k < kNumErrorKinds; ++k) {
        ASSERT_TRUE(f.errors[k].has_value()) << ErrorKindName(k);
        EXPECT_EQ(*f.errors[k], 0.0) << ErrorKindName(k);
      }
    }
    for (int k = 0; k < kNumErrorKinds; ++k) {
      EXPECT_EQ(t.summary.errors[k].count, t.frames.size());
      EXPECT_EQ(t.summary.errors[k].mean_abs, 0.0);
      EXPECT_EQ(t.summary.errors[k].rms, 0.0);
    }
  }
  EXPECT_EQ(r.phantoms.total, 0u);
  EXPECT_EQ(r.phantoms.max_per_frame, 0u);
  EXPECT_EQ(r.phantoms.per_frame.size(), 40u);
  EXPECT_EQ(r.detections_on_clutter, 40u);  // the tree absorbs its own windows
  EXPECT_EQ(r.detections_on_targets, 40u + 40u + 23u);
  EXPECT_EQ(r.missing_detection_frames, 0u);
  EXPECT_EQ(r.overall.frames_present, 103u);
  EXPECT_DOUBLE_EQ(r.overall.confidence, 1.0);
  ASSERT_EQ(r.labels.size(), 3u);
  EXPECT_EQ(r.labels[0].label, "stop");
  EXPECT_EQ(r.labels[2].label, "yield");
  ASSERT_TRUE(r.mean_latency_ms.has_value());
  EXPECT_DOUBLE_EQ(*r.mean_latency_ms, 0.5);
}

TEST(EvaluateTest, NormalizedDistanceIsRangeOverGeometricMeanSize) {
  const std::vector<TruthFrame> truth = StandardDrive();
  const EvalReport r = Evaluate(truth, AsDetections(truth), EvalOptions{});
  const TargetFrame& f = Target(r, "vehicle-1").frames[17];
  const TruthObject& o = TruthOf(truth, 17, "vehicle-1");
  EXPECT_DOUBLE_EQ(f.range_m, Norm(o.position_m));
  EXPECT_DOUBLE_EQ(*f.normalized_distance, Norm(o.position_m) / std::sqrt(1.8 * 1.5));
}

TEST(EvaluateTest, FivePercentRangeBias) {
  const std::vector<TruthFrame> truth = StandardDrive();
  const auto biased = AsDetections(truth, [](Detection& d) {
    for (double& c : d.position_m) c *= 1.05;
  });
  const EvalReport r = Evaluate(truth, biased, EvalOptions{});
  for (const TargetResult& t : r.targets) {
    SCOPED_TRACE(t.id);
    EXPECT_DOUBLE_EQ(t.summary.confidence, 1.0);
    for (const TargetFrame& f : t.frames) {
      const TruthObject& o = TruthOf(truth, f.frame, t.id);
      const double distance = Norm(o.position_m);
      EXPECT_NEAR(*f.errors[kErrorRange], 0.05, 1e-9) << "frame " << f.frame;
      EXPECT_NEAR(*f.errors[kErrorZ], 0.05 * o.position_m[2] / distance, 1e-9);
      EXPECT_NEAR(*f.errors[kErrorX], 0.05 * o.position_m[0] / distance, 1e-9);
      EXPECT_NEAR(*f.errors[kErrorY], 0.05 * o.position_m[1] / distance, 1e-9);
      EXPECT_EQ(*f.errors[kErrorWidth], 0.0);
    }
    EXPECT_NEAR(t.summary.errors[kErrorRange].bias, 0.05, 1e-9);
    EXPECT_NEAR(t.summary.errors[kErrorRange].median_abs, 0.05, 1e-9);
    EXPECT_NEAR(t.summary.errors[kErrorRange].rms, 0.05, 1e-9);
  }
  EXPECT_NEAR(r.overall.errors[kErrorRange].mean_abs, 0.05, 1e-9);
}

TEST(EvaluateTest, RangeCorrespondenceJudgesTheImpliedDisparity) {
  // A 20 % range bias implies d_eq = d / 1.2, an error of d / 6: within the
  // one-pixel tolerance exactly when the true disparity is at most 6 px.
  const std::vector<TruthFrame> truth = StandardDrive();
  const auto biased = AsDetections(truth, [](Detection& d) {
    for (double& c : d.position_m) c *= 1.2;
    d.disparity_px = 1e6;  // ignored in range mode
  });
  EvalOptions options;
  options.correspondence = Correspondence::kRange;
  const EvalReport r = Evaluate(truth, biased, options);
  int near = 0, far = 0;
  for (const TargetResult& t : r.targets)
    for (const TargetFrame& f : t.frames) {
      const double d = TruthOf(truth, f.frame, t.id).disparity_px;
      EXPECT_EQ(f.detected, d / 6 <= 1.0) << t.id << " frame " << f.frame << " d " << d;
      EXPECT_TRUE(f.selected);
      (d / 6 <= 1.0 ? far : near) += 1;
    }
  EXPECT_GT(near, 0);
  EXPECT_GT(far, 0);
  // The same detections judged by their (absurd) disparity_px: nothing.
  EXPECT_EQ(Evaluate(truth, biased, EvalOptions{}).overall.frames_detected, 0u);
}

// Each window split into four quadrant blocks (Figure 4.5), each block
// carrying disparity_offset_px extra disparity.
std::vector<DetectionFrame> Blocked(const std::vector<TruthFrame>& truth, double disparity_offset_px) {
  std::vector<DetectionFrame> out;
  for (const TruthFrame& t : truth) {
    DetectionFrame d;
    d.frame = t.frame;
    for (const TruthObject& o : t.objects) {
      for (int q = 0; q < 4; ++q) {
        Detection block = AsDetection(o);
        block.bbox = BoxPx{o.bbox.x + (q % 2) * o.bbox.w / 2, o.bbox.y + (q / 2) * o.bbox.h / 2,
                           o.bbox.w / 2, o.bbox.h / 2};
        block.size_m = {o.size_m[0] / 2, o.size_m[1] / 2};
        block.disparity_px += disparity_offset_px;
        d.objects.push_back(block);
      }
    }
    out.push_back(std::move(d));
  }
  return out;
}

TEST(EvaluateTest, BlockingWithTheRightDisparityIsDetected) {
  const std::vector<TruthFrame> truth = StandardDrive();
  const EvalReport r = Evaluate(truth, Blocked(truth, 0.0), EvalOptions{});
  for (const TargetResult& t : r.targets) {
    SCOPED_TRACE(t.id);
    EXPECT_DOUBLE_EQ(t.summary.confidence, 1.0);
    for (const TargetFrame& f : t.frames) {
      EXPECT_EQ(f.detections_on, 4);
      EXPECT_TRUE(f.detected);
      // Measured on one block: half the true size, position exact.
      EXPECT_DOUBLE_EQ(*f.errors[kErrorWidth], -0.5);
      EXPECT_DOUBLE_EQ(*f.errors[kErrorHeight], -0.5);
      EXPECT_EQ(*f.errors[kErrorX], 0.0);
    }
  }
  EXPECT_EQ(r.phantoms.total, 0u);
  EXPECT_EQ(r.detections_on_clutter, 4u * 40u);  // the tree's blocks are still on the tree
}

TEST(EvaluateTest, BlockingWithWrongDisparityIsSelectedButNotDetected) {
  const std::vector<TruthFrame> truth = StandardDrive();
  const EvalReport r = Evaluate(truth, Blocked(truth, 2.0), EvalOptions{});
  for (const TargetResult& t : r.targets) {
    SCOPED_TRACE(t.id);
    EXPECT_EQ(t.summary.confidence, 0.0);
    EXPECT_EQ(t.summary.frames_selected, t.frames.size());
    EXPECT_EQ(t.summary.frames_detected, 0u);
    for (const TargetFrame& f : t.frames) {
      EXPECT_FALSE(f.detected);
      for (const auto& e : f.errors) EXPECT_FALSE(e.has_value());
    }
    EXPECT_EQ(t.summary.errors[kErrorX].count, 0u);
  }
  // One block right among wrong ones is enough.
  std::vector<DetectionFrame> mixed = Blocked(truth, 2.0);
  for (DetectionFrame& d : mixed) d.objects[0].disparity_px -= 2.0;  // first block of stop-1
  const EvalReport m = Evaluate(truth, mixed, EvalOptions{});
  EXPECT_DOUBLE_EQ(Target(m, "stop-1").summary.confidence, 1.0);
  EXPECT_EQ(Target(m, "vehicle-1").summary.confidence, 0.0);
}

TEST(EvaluateTest, TheMeasuringWindowIsTheCorrespondedOneCoveringMostOfTheTarget) {
  const std::vector<TruthFrame> truth = StandardDrive();
  std::vector<DetectionFrame> dets = AsDetections(truth);
  // Frame 30: add a small block of stop-1 with a perfect size claim but a
  // wrong range, before the full window; the full window must measure it.
  const TruthObject& stop = TruthOf(truth, 30, "stop-1");
  Detection block = AsDetection(stop);
  block.bbox.w /= 3;
  block.position_m[2] *= 2;
  dets[30].objects.insert(dets[30].objects.begin(), block);
  const EvalReport r = Evaluate(truth, dets, EvalOptions{});
  const TargetFrame& f = Target(r, "stop-1").frames[30];
  EXPECT_EQ(f.detections_on, 2);
  EXPECT_EQ(*f.errors[kErrorZ], 0.0);
}

TEST(EvaluateTest, PhantomsAreCountedAndClutterAbsorbsWindows) {
  const std::vector<TruthFrame> truth = StandardDrive();
  std::vector<DetectionFrame> dets = AsDetections(truth);
  // Windows far outside every object (and the image): phantoms.
  Detection phantom;
  phantom.bbox = BoxPx{-500, -500, 4, 4};
  dets[3].objects.push_back(phantom);
  dets[3].objects.push_back(phantom);
  dets[7].objects.push_back(phantom);
  // A quarter of the tree: on clutter, not a phantom.
  const TruthObject& tree = TruthOf(truth, 5, "tree-1");
  Detection on_tree = AsDetection(tree);
  on_tree.bbox.w /= 2;
  on_tree.bbox.h /= 2;
  dets[5].objects.push_back(on_tree);
  // Frame 20: stop-1's window replaced by one ten times as large around it:
  // it holds the sign but is not on it, so a phantom, and stop-1 is missed.
  for (Detection& d : dets[20].objects) {
    if (d.label != std::optional<std::string>("stop")) continue;
    const double cx = d.bbox.x + d.bbox.w / 2, cy = d.bbox.y + d.bbox.h / 2;
    d.bbox = BoxPx{cx - 5 * d.bbox.w, cy - 5 * d.bbox.h, 10 * d.bbox.w, 10 * d.bbox.h};
  }
  const EvalReport r = Evaluate(truth, dets, EvalOptions{});
  EXPECT_EQ(r.phantoms.total, 4u);
  EXPECT_EQ(r.phantoms.max_per_frame, 2u);
  EXPECT_DOUBLE_EQ(r.phantoms.mean_per_frame, 4.0 / 40.0);
  EXPECT_EQ(r.phantoms.per_frame[3], (std::pair<int64_t, int>{3, 2}));
  EXPECT_EQ(r.phantoms.per_frame[7].second, 1);
  EXPECT_EQ(r.phantoms.per_frame[20].second, 1);
  EXPECT_EQ(r.phantoms.per_frame[5].second, 0);
  EXPECT_EQ(r.detections_on_clutter, 41u);
  const TargetResult& stop = Target(r, "stop-1");
  EXPECT_FALSE(stop.frames[20].selected);
  EXPECT_FALSE(stop.frames[20].detected);
  EXPECT_DOUBLE_EQ(stop.frames[20].confidence, 10.0 / 11.0);
  EXPECT_EQ(stop.summary.frames_detected, 39u);
}

TEST(EvaluateTest, MissingDetectionFramesCountAsNotDetected) {
  const std::vector<TruthFrame> truth = StandardDrive();
  std::vector<DetectionFrame> dets = AsDetections(truth);
  dets.erase(dets.begin() + 10, dets.begin() + 15);  // frames 10..14 never written
  const EvalReport r = Evaluate(truth, dets, EvalOptions{});
  EXPECT_EQ(r.missing_detection_frames, 5u);
  EXPECT_EQ(r.detection_frames, 35u);
  EXPECT_EQ(r.phantoms.per_frame.size(), 40u);
  const TargetResult& stop = Target(r, "stop-1");
  EXPECT_FALSE(stop.frames[12].detected);
  EXPECT_DOUBLE_EQ(stop.frames[12].confidence, 6.0 / 11.0);  // window 7..17, 10..14 missed
  EXPECT_DOUBLE_EQ(stop.frames[4].confidence, 1.0);          // window 0..9 (cut at the start)
  EXPECT_DOUBLE_EQ(stop.frames[5].confidence, 10.0 / 11.0);  // window 0..10, 10 missed
}

TEST(EvaluateTest, DetectionsFrameNotInTheTruthIsAnError) {
  const std::vector<TruthFrame> truth = StandardDrive();
  std::vector<DetectionFrame> dets = AsDetections(truth);
  dets.push_back(DetectionFrame{999, 0, {}});
  try {
    Evaluate(truth, dets, EvalOptions{});
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("frame 999"));
  }
  std::swap(dets[3], dets[4]);
  dets.pop_back();
  EXPECT_THROW(Evaluate(truth, dets, EvalOptions{}), std::invalid_argument);
}

TEST(EvaluateTest, TargetLabelsOverrideTheClutterRule) {
  const std::vector<TruthFrame> truth = StandardDrive();
  EvalOptions options;
  options.target_labels = {"stop", "tree"};
  const EvalReport r = Evaluate(truth, AsDetections(truth), options);
  ASSERT_EQ(r.targets.size(), 2u);
  EXPECT_EQ(r.targets[0].id, "stop-1");
  EXPECT_EQ(r.targets[1].id, "tree-1");
  EXPECT_EQ(r.detections_on_clutter, 40u + 23u);  // vehicle and yield now absorb only
  EXPECT_EQ(r.phantoms.total, 0u);
}

TEST(EvaluateTest, BadTruthIsRefusedNamingTheFrame) {
  std::vector<TruthFrame> truth = StandardDrive();
  truth[6].objects.push_back(truth[6].objects.front());
  try {
    ValidateTruth(truth);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("frame 6"));
    EXPECT_THAT(e.what(), HasSubstr("stop-1"));
  }
  truth = StandardDrive();
  truth[9].objects.front().label = "yield";
  EXPECT_THROW(Evaluate(truth, {}, EvalOptions{}), std::invalid_argument);
}

TEST(EvaluateTest, NoDetectionsAtAll) {
  const std::vector<TruthFrame> truth = StandardDrive();
  const EvalReport r = Evaluate(truth, {}, EvalOptions{});
  EXPECT_EQ(r.missing_detection_frames, 40u);
  EXPECT_EQ(r.overall.confidence, 0.0);
  EXPECT_EQ(r.overall.errors[kErrorX].count, 0u);
  EXPECT_FALSE(r.mean_latency_ms.has_value());
}

TEST(EvalOptionsTest, CheckNamesTheBadField) {
  EXPECT_EQ(EvalOptions{}.Check(), "");
  EvalOptions o;
  o.containment = 0;
  EXPECT_THAT(o.Check(), HasSubstr("containment"));
  o = {};
  o.containment = 1.5;
  EXPECT_THAT(o.Check(), HasSubstr("containment"));
  o = {};
  o.window_half_width = -1;
  EXPECT_THAT(o.Check(), HasSubstr("window_half_width"));
  o = {};
  o.disparity_tolerance_px = std::nan("");
  EXPECT_THAT(o.Check(), HasSubstr("disparity_tolerance_px"));
  o = {};
  o.box_margin_px = -1;
  EXPECT_THAT(o.Check(), HasSubstr("box_margin_px"));
  o = {};
  o.target_labels = {""};
  EXPECT_THAT(o.Check(), HasSubstr("target_labels"));
  EXPECT_THROW(Evaluate(StandardDrive(), {}, o), std::invalid_argument);
}

TEST(EvalOptionsTest, DefaultTargetsAreEverythingButClutter) {
  const EvalOptions o;
  EXPECT_TRUE(o.IsTarget("stop"));
  EXPECT_TRUE(o.IsTarget("vehicle"));
  EXPECT_TRUE(o.IsTarget("crosshair"));
  EXPECT_FALSE(o.IsTarget("tree"));
  EXPECT_FALSE(o.IsTarget("pole"));
  EXPECT_FALSE(o.IsTarget("building"));
  EXPECT_EQ(ParseCorrespondence("range"), Correspondence::kRange);
  EXPECT_THROW(ParseCorrespondence("depth"), std::invalid_argument);
}

TEST(EvalErrorStatsTest, HandComputed) {
  const ErrorStats even = ComputeErrorStats({-1, 2, -3, 4});
  EXPECT_EQ(even.count, 4u);
  EXPECT_DOUBLE_EQ(even.bias, 0.5);
  EXPECT_DOUBLE_EQ(even.mean_abs, 2.5);
  EXPECT_DOUBLE_EQ(even.rms, std::sqrt(7.5));
  EXPECT_DOUBLE_EQ(even.median_abs, 2.5);
  const ErrorStats odd = ComputeErrorStats({0.3, -0.1, 0.2});
  EXPECT_DOUBLE_EQ(odd.median_abs, 0.2);
  EXPECT_EQ(ComputeErrorStats({}).count, 0u);
}

}  // namespace
}  // namespace raven::eval
