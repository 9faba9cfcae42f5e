// The Stop&Go baseline for one stereo pair (thesis Appendix A, after
// Daimler-Benz's Stop&Go [3, 12]): the system the thesis set out to compare
// RavenVision with and could not make work (A.1: "not implemented with
// measurable success"). Stages:
//
//   [rectify when the rig has M1..T]
//   -> pixel classification of BOTH images (A.2: Stop&Go's 81-class
//      contrast classifier, or the thesis's colour classifier; 72 valid
//      classes) and the row -> class -> column feature table (Figure A.2)
//   -> correspondence row by row, class by class (A.3, Figure A.6)
//   -> triangulation of every match through the rig's geometry (3.7)
//   -> data validation: world limits and the height histogram's ground
//      plane (A.4, Figures A.8-A.10)
//   -> clustering by a z-histogram, objects located at their rectangles'
//      centres (A.5, Figure A.12)
//   -> detections in the CONTRACT's form (label null).
//
// Stage timings (FramePipeline's StageTimings):
//   rectify_ms        rectification (OpenCV path only)
//   features_ms       classification of both images + feature tables (A.2)
//   correspondence_ms matching (A.3)
//   depth_ms          triangulation of the matches + validation (A.4)
//   zoom_ms           clustering and the detections (A.5): the stage that,
//                     like RavenVision's histogram zooming, groups features
//                     into objects
// Counts (PipelineCounts):
//   features          feature pixels of both images
//   corresponded      matched feature pairs
//   rejected_error    erroneous responses (A.3 rematch rule)
//   rejected_no_room  right-image features left unpaired
//   rejected_world    points outside the world limits (A.4, Figure A.10)
//   rejected_road     points below the ground plane, or on it (A.4)
//   windows           objects found by clustering; detections as usual.
// The stage-level statistics are kept in last_stats().
//
// A class because it owns the per-resolution buffers: once warm, Process()
// does not allocate.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "raven/core/rig.h"
#include "raven/core/stereo_geometry.h"
#include "raven/features/contrast_features.h"
#include "raven/pipeline/frame_pipeline.h"
#include "raven/range/depth_mapping.h"
#include "raven/stopgo/clustering.h"
#include "raven/stopgo/correspondence.h"
#include "raven/stopgo/feature_table.h"
#include "raven/stopgo/points.h"
#include "raven/stopgo/validation.h"

namespace raven::stopgo {

struct StopGoPipelineOptions {
  // Pixel classifier of both images (A.2). ContrastScheme::kFullContrast
  // (Stop&Go's, the default) or kColourContrast (the thesis's colour
  // classifier); the half-contrast schemes are RavenVision's and would leave
  // A.3 half of every pair. The thresholds are the feature stage's defaults.
  ContrastOptions features = [] {
    ContrastOptions o;
    o.scheme = ContrastScheme::kFullContrast;
    return o;
  }();
  // Correspondence (A.3). max_disparity_px is replaced by the disparity of
  // min_range_m when it is negative or larger.
  CorrespondenceOptions correspondence = [] {
    CorrespondenceOptions o;
    o.max_disparity_px = -1;
    return o;
  }();
  // Nearest range searched, metres: bounds the disparity search at
  // f s / min_range_m (f the rig's focal length in pixels, s the baseline),
  // as RavenVision's pipeline does. 2 m covers the drives' closest approach.
  double min_range_m = 2.0;
  ValidationOptions validation;   // A.4
  ClusteringOptions clustering;   // A.5
  // Replace clustering.min_features and clustering.min_link_gap_px by
  // ClusteringOptions::ForImageWidth(rig width) (the other clustering
  // fields are kept). On by default.
  bool clustering_for_width = true;

  // Empty when valid, else a message naming the bad field.
  std::string Check() const;
};

// Statistics of the last Process(), stage by stage.
struct StopGoFrameStats {
  ContrastResult right_features, left_features;
  CorrespondenceStats correspondence;
  int triangulation_failures = 0;  // matches with no point (parallel rays, behind the rig)
  ValidationResult validation;
  ClusteringResult clustering;
  int rejected_mapping = 0;  // objects the depth mapping could not place
};

class StopGoPipeline final : public FramePipeline {
 public:
  // Throws std::invalid_argument when the rig or the options are invalid.
  explicit StopGoPipeline(const Rig& rig, const StopGoPipelineOptions& options = {});

  // left, right: raw camera images, CV_8UC3, the rig's size (throws
  // std::invalid_argument otherwise). `result` is overwritten, its capacity
  // reused.
  void Process(const cv::Mat& left, const cv::Mat& right, PipelineFrameResult& result) override;

  const cv::Mat& matched_left() const override { return *left_used_; }
  const cv::Mat& matched_right() const override { return *right_used_; }

  // Intermediate results of the last Process() (for tests and annotation).
  const FeatureTable& right_table() const { return right_table_; }
  const FeatureTable& left_table() const { return left_table_; }
  const std::vector<FeatureMatch>& matches() const { return matches_; }
  const std::vector<FeaturePoint>& points() const { return points_; }  // after validation
  const std::vector<RangeObject>& objects() const { return objects_; }
  const StopGoFrameStats& last_stats() const { return stats_; }
  const StopGoPipelineOptions& options() const { return options_; }  // with the disparity bound set
  const StereoGeometry& geometry() const { return *geometry_; }

 private:
  Rig rig_;
  StopGoPipelineOptions options_;
  std::unique_ptr<StereoGeometry> geometry_;
  DepthMappingOptions mapping_;
  // Buffers reused frame to frame.
  cv::Mat left_rectified_, right_rectified_;
  const cv::Mat* left_used_ = nullptr;
  const cv::Mat* right_used_ = nullptr;
  FeatureSet right_features_, left_features_;
  ContrastWorkspace contrast_workspace_;
  FeatureTable right_table_, left_table_;
  std::vector<FeatureMatch> matches_;
  CorrespondenceWorkspace correspondence_workspace_;
  std::vector<FeaturePoint> points_;
  ValidationWorkspace validation_workspace_;
  std::vector<RangeObject> objects_;
  ClusteringWorkspace clustering_workspace_;
  StopGoFrameStats stats_;
};

}  // namespace raven::stopgo
