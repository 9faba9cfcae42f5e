// The whole pipeline on simulated frames with ground truth (the simulator
// is the tested library of synthetic data, STYLE "Tests").
#include "raven/pipeline/raven_pipeline.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>
#include <fstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "../testing/temp_dir.h"
#include "raven/eval/matching.h"
#include "raven/io/records.h"
#include "raven/io/rig_file.h"
#include "raven/pipeline/runner.h"
#include "raven/sim/simulate.h"
#include "raven/source/stereo_source.h"

namespace raven {
namespace {

const TruthObject* FindById(const TruthFrame& truth, const std::string& id) {
  for (const TruthObject& o : truth.objects)
    if (o.id == id) return &o;
  return nullptr;
}

double ContainedFraction(const BoxPx& d, const BoxPx& t) {
  const double x0 = std::max(d.x, t.x - 1), y0 = std::max(d.y, t.y - 1);
  const double x1 = std::min(d.x + d.w, t.x + t.w + 1), y1 = std::min(d.y + d.h, t.y + t.h + 1);
  if (x1 <= x0 || y1 <= y0) return 0;
  return (x1 - x0) * (y1 - y0) / d.Area();
}

// On the ideal rig, the SUV ahead is found at its range in most frames of
// the approach, with the disparity within one pixel (the thesis's proper
// correspondence, Figure 4.6). The range is judged on the median: at 60 m
// the SUV's disparity is ~1.2 px, where the 1-px tolerance admits any range
// from 0.5x to 6x.
TEST(RavenPipeline, FindsTheSuvOnTheIdealDrive) {
  sim::SimulationOptions options = sim::ScenarioOptions("ideal");
  options.frames = 12;
  sim::Simulator simulator(options);
  const Rig rig = simulator.NominalRig();
  RavenPipeline pipeline(rig);
  PipelineFrameResult result;
  sim::RenderedStereoFrame frame;
  int present = 0, found = 0;
  std::vector<double> range_errors;
  for (int f = 0; f < options.frames; ++f) {
    simulator.Render(f, &frame);
    pipeline.Process(frame.left, frame.right, result);
    const TruthObject* suv = FindById(frame.truth, "suv-1");
    if (!suv) continue;
    ++present;
    // The correctly corresponded detection most inside the SUV's box.
    const Detection* best = nullptr;
    double best_share = 0;
    for (const Detection& d : result.detections) {
      const double share = ContainedFraction(d.bbox, suv->bbox);
      if (share >= 0.5 && std::abs(d.disparity_px - suv->disparity_px) <= 1.0 &&
          (!best || share > best_share || (share == best_share && d.bbox.Area() > best->bbox.Area()))) {
        best = &d;
        best_share = share;
      }
    }
    if (!best) continue;
    ++found;
    range_errors.push_back(std::abs(best->position_m[2] - suv->position_m[2]) / suv->position_m[2]);
  }
  ASSERT_GT(present, 10);
  EXPECT_GE(found, present * 3 / 4) << found << " of " << present;
  ASSERT_FALSE(range_errors.empty());
  std::nth_element(range_errors.begin(), range_errors.begin() + range_errors.size() / 2,
                   range_errors.end());
  EXPECT_LT(range_errors[range_errors.size() / 2], 0.1);
}

// Issue 4: a misaligned rig with registration preprocessing finds the SUV
// as often as the aligned rig does, and clearly less often without it.
int SuvFramesFound(double shift_px, double roll_deg, PreprocessMode mode,
                   RegistrationApply apply = RegistrationApply::kWarp) {
  sim::SimulationOptions options = sim::ScenarioOptions("raven");
  options.frames = 60;
  options.aa = 2;
  options.left_misalignment.shift_px = shift_px;
  options.left_misalignment.roll_deg = roll_deg;
  sim::Simulator simulator(options);
  RavenPipelineOptions po;
  po.preprocess = mode;
  po.registration_apply = apply;
  RavenPipeline pipeline(simulator.NominalRig(), po);
  PipelineFrameResult result;
  sim::RenderedStereoFrame frame;
  int found = 0;
  for (int f = 20; f < 60; f += 4) {
    simulator.Render(f, &frame);
    pipeline.Process(frame.left, frame.right, result);
    EXPECT_EQ(result.registration.ran, mode != PreprocessMode::kOff);
    const TruthObject* suv = FindById(frame.truth, "suv-1");
    if (!suv) continue;
    for (const Detection& d : result.detections)
      if (ContainedFraction(d.bbox, suv->bbox) >= 0.5 &&
          std::abs(d.disparity_px - suv->disparity_px) <= 1.0) {
        ++found;
        break;
      }
  }
  if (mode != PreprocessMode::kOff) {
    EXPECT_TRUE(result.registration.applied);
    EXPECT_NEAR(result.registration.shift_px, shift_px, 0.25);
    EXPECT_NEAR(result.registration.roll_deg, roll_deg, 0.15);
  }
  return found;
}

TEST(RavenPipeline, RegistrationRestoresAMisalignedRig) {
  const int aligned = SuvFramesFound(0, 0, PreprocessMode::kOff);
  const int corrected = SuvFramesFound(4, 1.5, PreprocessMode::kOn);
  const int on_read = SuvFramesFound(4, 1.5, PreprocessMode::kOn, RegistrationApply::kOnRead);
  const int uncorrected = SuvFramesFound(4, 1.5, PreprocessMode::kOff);
  EXPECT_GE(aligned, 8);
  EXPECT_GE(corrected, aligned - 1);
  EXPECT_GE(on_read, aligned - 1);
  EXPECT_LT(uncorrected, aligned - 2);
}

// The signs of the `raven` drive (160x120, 3-20 px): frames in which a
// detection is on the sign as `raven eval` assigns detections (eval::
// AssignDetections: >= half of its box inside the sign's box grown by 1 px,
// and no larger share inside another object, the facade or tree behind)
// with the disparity within 1 px, and the median |width error| of those
// detections' boxes (pixels) and of their sizes (metres: width and height).
struct SignFinding {
  int present = 0, found = 0;
  double median_width_error = 1;
  double median_size_error = 1;
  int phantoms = 0;  // detections on no truth object, over the same frames
};

SignFinding FindSigns(const RavenPipelineOptions& po) {
  sim::SimulationOptions options = sim::ScenarioOptions("raven");
  options.frames = 60;
  sim::Simulator simulator(options);
  RavenPipeline pipeline(simulator.NominalRig(), po);
  PipelineFrameResult result;
  sim::RenderedStereoFrame frame;
  SignFinding s;
  std::vector<double> width_errors, size_errors;
  const eval::EvalOptions eval_options;
  for (int f = 0; f < options.frames; ++f) {
    simulator.Render(f, &frame);
    pipeline.Process(frame.left, frame.right, result);
    if (f < 20 || f % 2) continue;  // registration settles; every other frame of the approach
    const std::vector<int> on = eval::AssignDetections(result.detections, frame.truth.objects, eval_options);
    s.phantoms += static_cast<int>(std::count(on.begin(), on.end(), -1));
    for (const char* id : {"stop-1", "do-not-enter-1", "merge-left-1", "crosswalk-1"}) {
      const TruthObject* sign = FindById(frame.truth, id);
      if (!sign || sign->bbox.w < 4 || sign->bbox.x + sign->bbox.w >= 159) continue;
      ++s.present;
      const int index = static_cast<int>(sign - frame.truth.objects.data());
      double best = -1, best_size = -1;
      for (size_t k = 0; k < result.detections.size(); ++k) {
        const Detection& d = result.detections[k];
        if (on[k] != index || std::abs(d.disparity_px - sign->disparity_px) > 1.0) continue;
        const double e = std::abs(d.bbox.w - sign->bbox.w) / sign->bbox.w;
        const double size = 0.5 * (std::abs(d.size_m[0] / sign->size_m[0] - 1) +
                                   std::abs(d.size_m[1] / sign->size_m[1] - 1));
        if (best_size < 0 || size < best_size) best_size = size;
        if (best < 0 || e < best) best = e;
      }
      if (best >= 0) {
        ++s.found;
        width_errors.push_back(best);
        size_errors.push_back(best_size);
      }
    }
  }
  if (!width_errors.empty()) {
    std::nth_element(width_errors.begin(), width_errors.begin() + width_errors.size() / 2,
                     width_errors.end());
    s.median_width_error = width_errors[width_errors.size() / 2];
    std::nth_element(size_errors.begin(), size_errors.begin() + size_errors.size() / 2, size_errors.end());
    s.median_size_error = size_errors[size_errors.size() / 2];
  }
  return s;
}

// Colour window fitting (cluster/window_fit.h) with the colour contrast
// classifier finds more signs, with tighter boxes, than the thesis's
// bin-sized zoom windows on scheme (d) features.
TEST(RavenPipeline, WindowFittingFindsTheSignsWithTheirSize) {
  RavenPipelineOptions thesis;
  thesis.fit_windows = false;
  thesis.features = ContrastOptions{};  // scheme (d)
  const SignFinding before = FindSigns(thesis);
  const SignFinding now = FindSigns(RavenPipelineOptions{});
  std::printf("signs present %d: found %d -> %d, median |width error| %.2f -> %.2f\n",
              now.present, before.found, now.found, before.median_width_error,
              now.median_width_error);
  ASSERT_GT(now.present, 40);
  EXPECT_EQ(now.present, before.present);
  EXPECT_GE(now.found, now.present * 8 / 10) << now.found << " of " << now.present;
  EXPECT_GT(now.found, before.found);
  EXPECT_LT(now.median_width_error, 0.3);
  EXPECT_LT(now.median_width_error, before.median_width_error);
}

// Sub-pixel edges (cluster/subpixel_edges.h): the signs' sizes in metres
// measured from their fitted boxes' edges placed between pixels are nearer
// the truth than from the whole-pixel boxes; the signs found as often.
TEST(RavenPipeline, SubpixelEdgesMeasureTheSignsSizes) {
  RavenPipelineOptions off;
  off.subpixel_edges.enabled = false;
  const SignFinding before = FindSigns(off);
  const SignFinding now = FindSigns(RavenPipelineOptions{});
  std::printf("median |size error| %.3f -> %.3f, signs found %d -> %d of %d\n", before.median_size_error,
              now.median_size_error, before.found, now.found, now.present);
  EXPECT_EQ(now.found, before.found);
  EXPECT_LT(now.median_size_error, 0.9 * before.median_size_error);
}

// The depth-edge test (match/depth_edge.h) reports a window across an
// object's side as the half its match came from: fewer phantoms, the signs
// found as often.
TEST(RavenPipeline, DepthEdgeTestCutsPhantomsAndKeepsTheSigns) {
  RavenPipelineOptions off;
  off.depth_edge.min_width_px = 0;
  const SignFinding before = FindSigns(off);
  const SignFinding now = FindSigns(RavenPipelineOptions{});
  std::printf("phantoms %d -> %d, signs found %d -> %d of %d\n", before.phantoms, now.phantoms, before.found,
              now.found, now.present);
  ASSERT_GT(before.phantoms, 5);
  EXPECT_LT(now.phantoms, before.phantoms * 4 / 5);
  EXPECT_GE(now.found, before.found - 1);
}

// Zoom windows on nothing conspicuous (window fit kLowContrast) are not
// corresponded: fewer phantoms, the signs found as often.
TEST(RavenPipeline, LowContrastWindowsAreNotCorresponded) {
  RavenPipelineOptions keep;
  keep.correspond_low_contrast_windows = true;
  const SignFinding before = FindSigns(keep);
  const SignFinding now = FindSigns(RavenPipelineOptions{});
  std::printf("phantoms %d -> %d, signs found %d -> %d of %d\n", before.phantoms, now.phantoms, before.found,
              now.found, now.present);
  EXPECT_LT(now.phantoms, before.phantoms);
  EXPECT_GE(now.found, before.found - 1);
  // Counted, and only with window fitting (without it there is no fit to
  // tell a low-contrast window by).
  const sim::RenderedStereoFrame frame = sim::RenderStereoFrame(sim::ScenarioOptions("raven"), 30);
  Rig rig;
  rig.camera_height_m = 1.5;
  PipelineFrameResult dropped, kept;
  RavenPipeline(rig).Process(frame.left, frame.right, dropped);
  RavenPipeline(rig, keep).Process(frame.left, frame.right, kept);
  EXPECT_GT(dropped.counts.low_contrast_dropped, 0);
  EXPECT_EQ(kept.counts.low_contrast_dropped, 0);
  EXPECT_LT(dropped.counts.windows, kept.counts.windows);
  RavenPipelineOptions unfitted;
  unfitted.fit_windows = false;
  PipelineFrameResult plain;
  RavenPipeline(rig, unfitted).Process(frame.left, frame.right, plain);
  EXPECT_EQ(plain.counts.low_contrast_dropped, 0);
}

// The patch check drops matches whose pixels contradict them: over the
// first frames of the `raven` drive, most of what it drops lies on an
// object at a disparity more than 1 px off the object's (a pole matched 5
// to 30 px too near), hardly any of it at the right one.
TEST(RavenPipeline, PatchCheckDropsMatchesThePixelsContradict) {
  sim::SimulationOptions options = sim::ScenarioOptions("raven");
  options.frames = 6;
  sim::Simulator simulator(options);
  RavenPipelineOptions off;
  off.patch_check.enabled = false;
  RavenPipeline with(simulator.NominalRig()), without(simulator.NominalRig(), off);
  PipelineFrameResult a, b;
  sim::RenderedStereoFrame frame;
  const eval::EvalOptions eval_options;
  int right_with = 0, right_without = 0, wrong_with = 0, wrong_without = 0, rejected = 0;
  const auto count = [&](const PipelineFrameResult& r, int& right, int& wrong) {
    const std::vector<int> on = eval::AssignDetections(r.detections, frame.truth.objects, eval_options);
    for (size_t k = 0; k < r.detections.size(); ++k) {
      if (on[k] < 0) continue;
      const double off_by = std::abs(r.detections[k].disparity_px - frame.truth.objects[on[k]].disparity_px);
      (off_by <= 1.0 ? right : wrong) += 1;
    }
  };
  for (int f = 0; f < options.frames; ++f) {
    simulator.Render(f, &frame);
    with.Process(frame.left, frame.right, a);
    without.Process(frame.left, frame.right, b);
    count(a, right_with, wrong_with);
    count(b, right_without, wrong_without);
    rejected += a.counts.rejected_patch;
    EXPECT_EQ(b.counts.rejected_patch, 0);
  }
  std::printf("on an object, more than 1 px off: %d -> %d; within 1 px: %d -> %d; rejected %d\n",
              wrong_without, wrong_with, right_without, right_with, rejected);
  EXPECT_GT(rejected, 0);
  EXPECT_LT(wrong_with, wrong_without - rejected / 2);
  EXPECT_GE(right_with, right_without - rejected / 4);
}

TEST(RavenPipeline, AutoPreprocessingIsOffForCalibratedRigs) {
  const sim::RenderedStereoFrame frame = sim::RenderStereoFrame(sim::ScenarioOptions("ideal"), 30);
  Rig rig;
  rig.image_width = frame.left.cols;
  rig.image_height = frame.left.rows;
  const double f = 0.5 * rig.image_width / std::tan(28.5 * M_PI / 180);
  OpenCvCalibration cal;
  cal.M1 = (cv::Mat_<double>(3, 3) << f, 0, 0.5 * (rig.image_width - 1), 0, f,
            0.5 * (rig.image_height - 1), 0, 0, 1);
  cal.M2 = cal.M1.clone();
  cal.D1 = cv::Mat::zeros(1, 5, CV_64F);
  cal.D2 = cal.D1.clone();
  cal.R = cv::Mat::eye(3, 3, CV_64F);
  cal.T = (cv::Mat_<double>(3, 1) << -rig.baseline_m, 0, 0);
  rig.calibration = cal;
  RavenPipeline calibrated(rig);
  PipelineFrameResult result;
  calibrated.Process(frame.left, frame.right, result);
  EXPECT_FALSE(result.registration.ran);
  rig.calibration.reset();
  RavenPipeline plain(rig);
  plain.Process(frame.left, frame.right, result);
  EXPECT_TRUE(result.registration.ran);
  // The ideal rig is aligned: auto applies nothing below 0.1 px.
  EXPECT_FALSE(result.registration.applied);
}

TEST(RavenPipeline, ReportsStageTimesAndCounts) {
  const sim::RenderedStereoFrame frame = sim::RenderStereoFrame(sim::ScenarioOptions("raven"), 30);
  Rig rig;
  rig.camera_height_m = 1.5;
  RavenPipeline pipeline(rig);
  PipelineFrameResult result;
  pipeline.Process(frame.left, frame.right, result);
  EXPECT_GT(result.counts.features, 100);
  EXPECT_GT(result.counts.windows, 0);
  EXPECT_EQ(result.counts.detections, static_cast<int>(result.detections.size()));
  EXPECT_GE(result.timings.total_ms, result.timings.features_ms);
  for (const Detection& d : result.detections) {
    EXPECT_FALSE(d.label.has_value());
    EXPECT_GT(d.position_m[2], 0.0);
    EXPECT_GE(d.score, 0.0);
    EXPECT_LE(d.score, 1.0);
  }
}

TEST(RavenPipeline, RefusesFramesOfTheWrongSize) {
  RavenPipeline pipeline(Rig{});
  PipelineFrameResult result;
  cv::Mat small(60, 80, CV_8UC3, cv::Scalar::all(0));
  EXPECT_THROW(pipeline.Process(small, small, result), std::invalid_argument);
  cv::Mat gray(120, 160, CV_8UC1);
  EXPECT_THROW(pipeline.Process(gray, gray, result), std::invalid_argument);
  RavenPipelineOptions bad;
  bad.min_range_m = 0;
  EXPECT_THROW(RavenPipeline(Rig{}, bad), std::invalid_argument);
}

// The run loop: one line per processed frame, in frame order, none for a
// skipped pair, and the frame numbers of the sequence folder.
TEST(RunPipeline, OneLinePerProcessedFrame) {
  testing::TempDir dir;
  sim::SimulationOptions options = sim::ScenarioOptions("raven");
  options.frames = 5;
  sim::Simulate(options, dir / "seq");
  // Break frame 2: a truncated right image must be skipped, not mis-paired.
  const std::string broken = dir / "seq/right/000002.png";
  std::filesystem::resize_file(broken, 40);
  const Rig rig = ReadRigFile(dir / "seq/rig.yml");
  SourceOptions source_options;
  source_options.expected_size = cv::Size(rig.image_width, rig.image_height);
  auto source = OpenSequenceFolder(dir / "seq", source_options);
  RavenPipeline pipeline(rig);
  RunOptions run;
  run.detections_path = dir / "det.jsonl";
  run.video_path = dir / "annotated.avi";
  run.stage_timings = true;
  std::vector<std::string> warnings;
  const RunSummary s =
      RunPipeline(*source, pipeline, run, {}, [&](const std::string& w) { warnings.push_back(w); });
  EXPECT_EQ(s.frames_processed, 4);
  EXPECT_EQ(s.frames_skipped, 1);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_THAT(warnings[0], ::testing::HasSubstr("000002.png"));
  const auto frames = ReadDetectionsFile(dir / "det.jsonl");
  ASSERT_EQ(frames.size(), 4u);
  EXPECT_EQ(frames[0].frame, 0);
  EXPECT_EQ(frames[2].frame, 3);  // 2 was skipped
  std::ifstream in(dir / "det.jsonl");
  std::string line;
  std::getline(in, line);
  EXPECT_TRUE(nlohmann::json::parse(line).contains("timings_ms"));
  EXPECT_TRUE(std::filesystem::exists(dir / "annotated.avi"));
  EXPECT_GT(std::filesystem::file_size(dir / "annotated.avi"), 1000u);
}

}  // namespace
}  // namespace raven
