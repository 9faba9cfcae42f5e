// The Stop&Go pipeline end to end on simulated frames with ground truth
// (the simulator is the tested library of synthetic data, STYLE "Tests").
#include "raven/stopgo/stopgo_pipeline.h"

#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "raven/sim/simulate.h"

namespace raven::stopgo {
namespace {

const TruthObject* FindById(const TruthFrame& truth, const std::string& id) {
  for (const TruthObject& o : truth.objects)
    if (o.id == id) return &o;
  return nullptr;
}

// Share of the detection box inside the truth box grown by 1 px (the
// evaluator's "on" test, raven/eval/options.h).
double ContainedFraction(const BoxPx& d, const BoxPx& t) {
  const double x0 = std::max(d.x, t.x - 1), y0 = std::max(d.y, t.y - 1);
  const double x1 = std::min(d.x + d.w, t.x + t.w + 1), y1 = std::min(d.y + d.h, t.y + t.h + 1);
  if (x1 <= x0 || y1 <= y0) return 0;
  return (x1 - x0) * (y1 - y0) / d.Area();
}

// The best detection of a target: on it, within one pixel of its
// disparity (the thesis's proper correspondence, Figure 4.6), largest.
const Detection* DetectionOn(const std::vector<Detection>& detections, const TruthObject& t) {
  const Detection* best = nullptr;
  for (const Detection& d : detections) {
    if (ContainedFraction(d.bbox, t.bbox) < 0.5 || std::abs(d.disparity_px - t.disparity_px) > 1.0) continue;
    if (!best || d.bbox.Area() > best->bbox.Area()) best = &d;
  }
  return best;
}

sim::SimulationOptions IdealDrive(int width, int height) {
  sim::SimulationOptions options = sim::ScenarioOptions("ideal");
  options.width = width;
  options.height = height;
  options.aa = 2;  // enough for clean edges, a quarter of the default's ray casting
  return options;
}

// A small ideal frame: the SUV ahead and the signs near by are found at
// their ranges (z within 5 %, the goal for the median).
TEST(StopGoPipeline, RangesTargetsOnAnIdealFrame) {
  const sim::SimulationOptions options = IdealDrive(320, 240);
  sim::Simulator simulator(options);
  StopGoPipeline pipeline(simulator.NominalRig());
  PipelineFrameResult result;
  sim::RenderedStereoFrame frame;
  int checked = 0;
  const std::vector<std::pair<int, std::string>> cases = {{40, "suv-1"}, {40, "crosswalk-1"}, {46, "suv-1"}};
  int rendered = -1;
  for (const auto& [f, id] : cases) {
    if (f != rendered) {
      simulator.Render(f, &frame);
      pipeline.Process(frame.left, frame.right, result);
      rendered = f;
    }
    const TruthObject* t = FindById(frame.truth, id);
    ASSERT_NE(t, nullptr) << id << " frame " << f;
    const Detection* d = DetectionOn(result.detections, *t);
    ASSERT_NE(d, nullptr) << id << " not detected in frame " << f;
    // Range only: a close target breaks into blocks (4.3.3) whose x and
    // size are the block's, not the target's.
    EXPECT_NEAR(d->position_m[2], t->position_m[2], 0.05 * t->position_m[2]) << id << " frame " << f;
    EXPECT_GT(d->score, 0.0);
    EXPECT_LE(d->score, 1.0);
    EXPECT_FALSE(d->label.has_value());
    ++checked;
  }
  EXPECT_EQ(checked, 3);
}

TEST(StopGoPipeline, ReportsStagesAndCounts) {
  const sim::SimulationOptions options = IdealDrive(160, 120);
  sim::Simulator simulator(options);
  StopGoPipeline pipeline(simulator.NominalRig());
  sim::RenderedStereoFrame frame;
  simulator.Render(40, &frame);
  PipelineFrameResult result;
  pipeline.Process(frame.left, frame.right, result);
  const StopGoFrameStats& s = pipeline.last_stats();
  EXPECT_EQ(result.counts.features, s.right_features.feature_count + s.left_features.feature_count);
  EXPECT_GT(s.right_features.feature_count, 100);
  EXPECT_EQ(pipeline.right_table().size(), s.right_features.feature_count);
  EXPECT_EQ(result.counts.corresponded, static_cast<int>(pipeline.matches().size()));
  EXPECT_EQ(s.correspondence.matched + s.correspondence.erroneous + s.correspondence.unpaired,
            s.correspondence.right_features);
  EXPECT_EQ(s.validation.input, result.counts.corresponded - s.triangulation_failures);
  EXPECT_EQ(s.validation.kept, static_cast<int>(pipeline.points().size()));
  EXPECT_TRUE(s.validation.ground_found);
  EXPECT_NEAR(s.validation.ground_y_m, -options.camera_height_m, 0.15);
  EXPECT_EQ(result.counts.windows, static_cast<int>(pipeline.objects().size()));
  EXPECT_EQ(result.counts.detections, static_cast<int>(result.detections.size()));
  EXPECT_GT(result.counts.detections, 0);
  const StageTimings& t = result.timings;
  for (double ms : {t.rectify_ms, t.features_ms, t.zoom_ms, t.correspondence_ms, t.depth_ms})
    EXPECT_GE(ms, 0.0);
  EXPECT_GE(t.total_ms, t.features_ms + t.correspondence_ms + t.depth_ms + t.zoom_ms);
  EXPECT_EQ(pipeline.matched_right().data, frame.right.data);  // view-angle model: no rectification
  // Every match lies within the disparity range set from min_range_m.
  const int max_d = pipeline.options().correspondence.max_disparity_px;
  EXPECT_GT(max_d, 0);
  for (const FeatureMatch& m : pipeline.matches()) {
    EXPECT_GE(m.disparity_px(), 1);
    EXPECT_LE(m.disparity_px(), max_d);
  }
  // Detections lie inside the image and in front of the rig.
  for (const Detection& d : result.detections) {
    EXPECT_GE(d.bbox.x, 0);
    EXPECT_LE(d.bbox.x + d.bbox.w, 160);
    EXPECT_GT(d.position_m[2], 0);
  }
}

// The colour classifier of A.2 drives the same stages.
TEST(StopGoPipeline, ColourClassifierWorksToo) {
  const sim::SimulationOptions options = IdealDrive(320, 240);
  const sim::RenderedStereoFrame frame = sim::RenderStereoFrame(options, 44);
  StopGoPipelineOptions colour;
  colour.features.scheme = ContrastScheme::kColourContrast;
  sim::Simulator simulator(options);
  StopGoPipeline pipeline(simulator.NominalRig(), colour);
  PipelineFrameResult result;
  pipeline.Process(frame.left, frame.right, result);
  const TruthObject* suv = FindById(frame.truth, "suv-1");
  ASSERT_NE(suv, nullptr);
  const Detection* d = DetectionOn(result.detections, *suv);
  ASSERT_NE(d, nullptr);
  EXPECT_NEAR(d->position_m[2], suv->position_m[2], 0.05 * suv->position_m[2]);
}

// With an OpenCV calibration in the rig (M1..T) the pipeline rectifies
// first and ranges through the rectified geometry; here the calibration
// describes the simulator's ideal cameras exactly.
TEST(StopGoPipeline, RectifiedPathRangesTheSuv) {
  const sim::SimulationOptions options = IdealDrive(320, 240);
  sim::Simulator simulator(options);
  Rig rig = simulator.NominalRig();
  const double fx = 0.5 * rig.image_width / std::tan(0.5 * rig.hfov_deg * CV_PI / 180.0);
  const double fy = 0.5 * rig.image_height / std::tan(0.5 * rig.vfov_deg * CV_PI / 180.0);
  OpenCvCalibration c;
  c.M1 = (cv::Mat_<double>(3, 3) << fx, 0, 0.5 * (rig.image_width - 1), 0, fy, 0.5 * (rig.image_height - 1), 0, 0, 1);
  c.M2 = c.M1.clone();
  c.D1 = cv::Mat::zeros(1, 5, CV_64F);
  c.D2 = cv::Mat::zeros(1, 5, CV_64F);
  c.R = cv::Mat::eye(3, 3, CV_64F);
  // A left-camera point seen from the right camera: the left camera sits
  // at x = -baseline (CONTRACT).
  c.T = (cv::Mat_<double>(3, 1) << -rig.baseline_m, 0, 0);
  rig.calibration = c;
  StopGoPipeline pipeline(rig);
  ASSERT_TRUE(pipeline.geometry().NeedsRectification());
  sim::RenderedStereoFrame frame;
  simulator.Render(44, &frame);
  PipelineFrameResult result;
  pipeline.Process(frame.left, frame.right, result);
  EXPECT_NE(pipeline.matched_right().data, frame.right.data);
  const TruthObject* suv = FindById(frame.truth, "suv-1");
  ASSERT_NE(suv, nullptr);
  // The rectified images differ from the raw ones by a small resampling
  // only; look for a detection at the SUV's range overlapping its box.
  bool found = false;
  for (const Detection& d : result.detections) {
    const bool overlaps = ContainedFraction(d.bbox, suv->bbox) >= 0.5;
    if (overlaps && std::abs(d.position_m[2] - suv->position_m[2]) < 0.05 * suv->position_m[2]) found = true;
  }
  EXPECT_TRUE(found);
}

TEST(StopGoPipeline, RejectsBadOptionsAndImages) {
  Rig rig;
  StopGoPipelineOptions options;
  options.features.scheme = ContrastScheme::kBlurredHalfContrast;
  EXPECT_THAT(options.Check(), ::testing::HasSubstr("features.scheme"));
  EXPECT_THROW(StopGoPipeline(rig, options), std::invalid_argument);
  options = {};
  options.min_range_m = 0;
  EXPECT_THAT(options.Check(), ::testing::HasSubstr("min_range_m"));
  options = {};
  options.clustering.min_features = 0;
  EXPECT_THAT(options.Check(), ::testing::HasSubstr("clustering.min_features"));
  options = {};
  options.validation.max_z_m = -1;
  EXPECT_THAT(options.Check(), ::testing::HasSubstr("validation.max_z_m"));
  Rig bad = rig;
  bad.baseline_m = -1;
  EXPECT_THROW(StopGoPipeline(bad, {}), std::invalid_argument);

  StopGoPipeline pipeline(rig);  // 160x120
  PipelineFrameResult result;
  const cv::Mat ok(120, 160, CV_8UC3, cv::Scalar(0, 0, 0));
  EXPECT_THROW(pipeline.Process(cv::Mat(120, 160, CV_8UC1), ok, result), std::invalid_argument);
  EXPECT_THROW(pipeline.Process(cv::Mat(100, 160, CV_8UC3), cv::Mat(100, 160, CV_8UC3), result),
               std::invalid_argument);
  // A blank pair: no features, no detections, no failure.
  pipeline.Process(ok, ok, result);
  EXPECT_TRUE(result.detections.empty());
  EXPECT_EQ(result.counts.features, 0);
}

TEST(StopGoPipeline, ClusteringDefaultsFollowTheWidth) {
  Rig rig;  // 160x120
  EXPECT_EQ(StopGoPipeline(rig).options().clustering.min_features, 4);
  StopGoPipelineOptions fixed;
  fixed.clustering_for_width = false;
  fixed.clustering.min_features = 9;
  EXPECT_EQ(StopGoPipeline(rig, fixed).options().clustering.min_features, 9);
  rig.image_width = 640;
  rig.image_height = 480;
  EXPECT_EQ(StopGoPipeline(rig).options().clustering.min_features, 8);
}

// The disparity bound follows min_range_m: f s / min_range_m.
TEST(StopGoPipeline, DisparityBoundFromTheNearestRange) {
  Rig rig;  // 160 px, 57 deg: f = 80 / tan(28.5 deg) = 147.3 px, s = 0.5 m
  StopGoPipelineOptions options;
  options.min_range_m = 4.0;
  EXPECT_EQ(StopGoPipeline(rig, options).options().correspondence.max_disparity_px, 19);  // ceil(18.4)
  options.correspondence.max_disparity_px = 10;  // a tighter bound is kept
  EXPECT_EQ(StopGoPipeline(rig, options).options().correspondence.max_disparity_px, 10);
}

}  // namespace
}  // namespace raven::stopgo
