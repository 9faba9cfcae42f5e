// What every per-frame stereo pipeline gives the runner (`raven run`): the
// RavenVision pipeline (raven_pipeline.h) and the Stop&Go baseline
// (raven/stopgo) both produce CONTRACT detections from one raw pair, so one
// runner, one JSON-lines writer and one annotated video serve both.
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "raven/core/rig.h"
#include "raven/core/stereo_geometry.h"
#include "raven/io/records.h"

namespace raven {

// Milliseconds spent in each stage of the last Process(). A pipeline whose
// stages differ maps its own onto these (its header says how).
struct StageTimings {
  double rectify_ms = 0, registration_ms = 0, features_ms = 0, zoom_ms = 0, correspondence_ms = 0,
         depth_ms = 0;
  double total_ms = 0;
};

// Why windows did not become detections in the last Process().
struct PipelineCounts {
  int features = 0;
  int windows = 0;            // after histogram zooming, merging and duplicate removal
  int duplicates_dropped = 0; // near-duplicate windows removed (duplicate_iou)
  int low_contrast_dropped = 0;  // zoom windows on nothing conspicuous, not corresponded
  int corresponded = 0;       // accepted by correspondence
  int rejected_error = 0, rejected_ambiguous = 0, rejected_no_room = 0;
  int fused_away = 0;         // windows absorbed by range fusion
  int rejected_road = 0, rejected_world = 0, rejected_infinite = 0;
  int depth_edge_splits = 0;  // windows across a depth edge reported as their matched half
  int rejected_interior = 0;    // windows whose interior matches at another range (depth_edge.h)
  int rejected_left_right = 0;  // windows whose match, matched back, lands elsewhere
  int rejected_patch = 0;       // windows whose band's rival matches their pixels better (patch_check.h)
  int detections = 0;
};

// What registration preprocessing (thesis 3.4) did to this frame.
struct RegistrationReport {
  bool ran = false;           // registration is on for this frame
  bool estimated = false;     // an estimate was made this frame (not every frame: estimate_every)
  bool applied = false;       // the correction was applied to the left image
  bool held = false;          // this frame's estimate was not trusted: last good value kept
  double shift_px = 0, roll_deg = 0;  // the correction applied (CONTRACT `register` convention)
  double confidence = 0;      // of this frame's own estimate
  double disparity_offset_px = 0;  // far-background disparity removed (yaw), when estimated
};

struct PipelineFrameResult {
  std::vector<Detection> detections;  // CONTRACT detection objects (label null)
  StageTimings timings;
  PipelineCounts counts;
  RegistrationReport registration;
};

class FramePipeline {
 public:
  virtual ~FramePipeline() = default;
  // left, right: raw camera images, CV_8UC3, the rig's size. `result` is
  // overwritten, its capacity reused.
  virtual void Process(const cv::Mat& left, const cv::Mat& right, PipelineFrameResult& result) = 0;
  // The right image the last Process() matched in (rectified or the input):
  // detections' boxes are in its pixels, so annotation draws on it.
  virtual const cv::Mat& matched_right() const = 0;
  // The left image the last Process() matched matched_right() against: the
  // rectified input with an OpenCV calibration, warped by the registration
  // correction when preprocessing applies it by warping (3.4; with
  // RegistrationApply::kOnRead the correction lives in the coordinates and
  // this image is not corrected). What a second matcher of the same pair
  // (the dense depth view) should read. Default: an empty image, for a
  // pipeline that keeps none.
  virtual const cv::Mat& matched_left() const;
};

// Shared by the pipelines' Process(): the input check and the rectification
// step that every pipeline starts with.
//
// Throws std::invalid_argument, prefixed by `who`, unless both images are
// CV_8UC3 of the rig's size.
void CheckPipelineInput(const std::string& who, const Rig& rig, const cv::Mat& left,
                        const cv::Mat& right);

// The pair a pipeline matches: the inputs as they are, or, when the rig has an
// OpenCV calibration (geometry.NeedsRectification()), their rectified copies
// in the given buffers (reused frame to frame).
struct MatchedPair {
  const cv::Mat* left = nullptr;
  const cv::Mat* right = nullptr;
};
MatchedPair RectifyIfCalibrated(const StereoGeometry& geometry, const cv::Mat& left,
                                const cv::Mat& right, cv::Mat& left_rectified,
                                cv::Mat& right_rectified);

}  // namespace raven
