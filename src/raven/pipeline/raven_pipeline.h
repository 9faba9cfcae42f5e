// The RavenVision pipeline for one stereo pair (thesis Figure 3.1):
// [rectify when the rig has an OpenCV calibration] -> contrast point
// features of the right image (4.3.1) -> histogram zooming into object
// windows (3.5) -> feature group correspondence against the left image
// (3.6) -> [optional fusion of blocks at one place and range, 4.3.3] ->
// depth mapping with road-surface and world-limit rejection (3.7, 4.3.2,
// A.4) -> detections in the CONTRACT's form.
//
// A class because it owns the per-resolution buffers: once warm, Process()
// does not allocate (STYLE "allocate once per resolution").
#pragma once

#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "raven/cluster/histogram_zoom.h"
#include "raven/cluster/subpixel_edges.h"
#include "raven/cluster/window_fit.h"
#include "raven/cluster/window_merge.h"
#include "raven/core/rig.h"
#include "raven/core/stereo_geometry.h"
#include "raven/features/contrast_features.h"
#include "raven/io/records.h"
#include "raven/match/feature_group_correspondence.h"
#include "raven/match/depth_edge.h"
#include "raven/match/left_right_check.h"
#include "raven/match/patch_check.h"
#include "raven/match/road_patch.h"
#include "raven/pipeline/frame_pipeline.h"
#include "raven/preprocess/registration.h"
#include "raven/range/depth_mapping.h"

namespace raven {

// Registration preprocessing (thesis 3.4, Figure 3.1's first stage).
enum class PreprocessMode {
  kOff,   // images used as they come
  kOn,    // estimate every frame, apply the Registrar's correction
  kAuto,  // as kOn for rigs without an OpenCV calibration (whose
          // rectification already aligns the rows: there, off); a correction
          // under auto_min_correction_px is not applied
};
// How the correction is applied: as the thesis did, transforming the left
// image's coordinates when correspondence reads it (4.2), or by warping the
// left image once per frame.
enum class RegistrationApply { kWarp, kOnRead };

struct RavenPipelineOptions {
  PreprocessMode preprocess = PreprocessMode::kAuto;
  RegistrationApply registration_apply = RegistrationApply::kWarp;
  RegistrarOptions registration;
  // kAuto applies a correction only when it moves some row by at least
  // this many pixels (|shift| + |tan roll| (W-1)/2): the cost of applying
  // buys nothing below the estimate's own precision (~0.05 px).
  double auto_min_correction_px = 0.1;
  // Contrast features: scheme (b), the colour contrast classifier (A.2),
  // with colour likeness 30, rather than the thesis's (d) - chosen on three
  // `raven` drives (seeds 1-3, 160x120, with window fitting; confidence
  // over normalized distance 5-40, phantoms per frame): (d) 0.863, 1.8;
  // (b) likeness 24: 0.926, 3.1; (b) 30: 0.931, 2.6; (b) 36: 0.913, 2.2.
  // The far signs whose red or yellow differs from the facade or tree
  // behind them in hue more than in brightness give the gray-level schemes
  // few contrast points, the colour classifier a full outline. On the `hd`
  // drive (normalized distance 3-60) 0.92 with (d), 0.94 with (b) 30.
  ContrastOptions features = [] {
    ContrastOptions o;
    o.scheme = ContrastScheme::kColourContrast;
    o.colour_likeness_threshold = 30.0;
    return o;
  }();
  // Overlapping windows are kept apart by default (OverlapMerge::kNone):
  // measured on the `raven` drive, confidence of detection 0.05 with the
  // thesis's union, 0.17 keeping the largest (4.5.1), 0.32 with none.
  HistogramZoomOptions zoom = [] {
    HistogramZoomOptions o;
    o.merge = OverlapMerge::kNone;
    return o;
  }();
  // Scale zoom's size-dependent fields to the rig's width
  // (HistogramZoomOptions::ForImageWidth), keeping merge, shrink, offset_grid
  // and keep_trace as given.
  bool zoom_for_width = true;
  // Bin size as a fraction of the image width when zoom_for_width. Measured
  // on the `raven` drive (160x120, `raven eval`, merge none, fusion off):
  // confidence of detection 0.17 with 16 px bins, 0.42 with 8, 0.52 with 6,
  // 0.52 with 4 (more phantoms): targets at 160x120 are 3-20 px wide, and a
  // bin much larger than a target pulls its window onto the clutter around it.
  double zoom_bin_fraction = 6.0 / 160.0;
  // Fit each zoom window to the colour region it lies on (window_fit.h)
  // before duplicates are dropped and the bands corresponded.
  bool fit_windows = true;
  // Check fitted windows with the zoom's edge-density test (window_fit.h
  // step 6; its densities are set from `zoom`).
  bool fit_edge_test = true;
  WindowFitOptions window_fit;
  // A fitted window's size from its edges placed between pixels by the
  // colours they cross (cluster/subpixel_edges.h), when it is reported as
  // fitted (not a half split off at a depth edge, not a fused block).
  SubpixelEdgeOptions subpixel_edges;
  // With fit_windows: a zoom window whose fit found nothing conspicuous
  // (WindowFitStatus::kLowContrast: no pixel of it stands out from the
  // colours around it by min_seed_contrast) is not corresponded. Such a
  // window lies on road, lawn, sky or facade, whose band matches at
  // whatever its borders' texture says (a grid window on the road edge
  // beside a car, ranged at the car). Measured (seeds 1-3 at 160x120 with
  // each seed's calibrated rig; mean of the targets' confidences, phantoms
  // per frame): kept 0.970, 0.43; dropped 0.969, 0.37. The hd drive: every
  // target's confidence and error the same, phantoms 3.32 -> 3.08.
  // Dropping the unbounded windows as well: 0.34 at 160x120 but hd
  // merge-left 0.97 -> 0.94 (a near sign larger than the largest search
  // region is found by its unfitted pieces); the too-small and
  // edge-unsupported ones as well: 0.35, 0.963. With the world limit over
  // the road (DepthMappingOptions::max_height_m): kept 0.970, 0.22;
  // dropped 0.969, 0.17.
  bool correspond_low_contrast_windows = false;
  // Windows that overlap a window with more features by at least this
  // intersection over union are dropped before correspondence (0: keep all).
  double duplicate_iou = 0.7;
  CorrespondenceOptions correspondence;
  // Nearest range searched, metres: bounds the disparity search at
  // f s / min_range_m (f the rig's focal length in pixels). The thesis's
  // near limit from camera separation was 0.5 m; 2 m covers the drives'
  // closest approach (3 m) with margin.
  double min_range_m = 2.0;
  // Fuse corresponded windows at about the same place and range (4.3.3's
  // remedy for blocking), after correspondence. Off by default: on the
  // `raven` drive it lowered the confidence of detection from 0.52 to 0.22
  // (fused blocks grow over neighbouring clutter at about the same range).
  bool fuse_by_range = false;
  FuseOptions fuse;                  // set from the image width when fuse_for_width
  bool fuse_for_width = true;
  DepthMappingOptions depth;
  // The road-patch test (match/road_patch.h; needs the rig's
  // camera_height_m) on every ranged window: patches of road are dropped
  // as road surface.
  RoadPatchOptions road_patch;
  // The depth-edge test (match/depth_edge.h) on every ranged window: a
  // window across a depth edge is reported as the half its match came from.
  DepthEdgeOptions depth_edge;
  // The left-right consistency check (match/left_right_check.h) on every
  // ranged window (after the depth-edge test, on what it reports).
  LeftRightCheckOptions left_right;
  // The patch check (match/patch_check.h) on every ranged window (after the
  // interior test, on what the depth-edge test reports): the band's rival
  // must not be the better match pixel for pixel.
  PatchCheckOptions patch_check;
  std::string Check() const;
};

class RavenPipeline final : public FramePipeline {
 public:
  // Throws std::invalid_argument when the rig or the options are invalid.
  RavenPipeline(const Rig& rig, const RavenPipelineOptions& options = {});

  // left, right: raw camera images, CV_8UC3, the rig's size. `result` is
  // overwritten, its capacity reused.
  void Process(const cv::Mat& left, const cv::Mat& right, PipelineFrameResult& result) override;

  // The images the pipeline matched (rectified or the inputs) and the
  // intermediate results of the last Process(), for annotation.
  const cv::Mat& matched_left() const override { return *left_used_; }
  const cv::Mat& matched_right() const override { return *right_used_; }
  const FeatureSet& features() const { return features_; }
  const HistogramZoomResult& zoom() const { return zoom_; }
  const StereoGeometry& geometry() const { return *geometry_; }
  const RavenPipelineOptions& options() const { return options_; }
  // The registration state after the last Process() (empty when off).
  const RegistrationState& registration() const { return registrar_.state(); }

 private:
  Rig rig_;
  RavenPipelineOptions options_;
  std::unique_ptr<StereoGeometry> geometry_;
  // Buffers reused frame to frame.
  cv::Mat left_rectified_, right_rectified_;
  Registrar registrar_;
  cv::Mat left_aligned_;
  cv::Matx23d left_from_aligned_;
  const cv::Mat* left_used_ = nullptr;
  const cv::Mat* right_used_ = nullptr;
  FeatureSet features_;
  ContrastWorkspace contrast_workspace_;
  HistogramZoomWorkspace zoom_workspace_;
  HistogramZoomResult zoom_;
  std::vector<cv::Rect> zoom_rects_;  // the zoom's windows, fitted when fit_windows
  std::vector<cv::Rect> zoom_windows_;  // the zoom's windows as it made them
  std::vector<WindowFit> fits_;
  std::vector<cv::Rect> second_rects_;  // second fits (window_fit.h step 7) and face boxes
  std::vector<int> second_of_;          // their zoom windows' indices
  WindowFitWorkspace fit_workspace_;
  std::vector<cv::Rect> window_rects_;
  std::vector<int> window_source_;  // per window: its index in zoom_rects_
  std::vector<int> order_;
  NearDuplicateWorkspace duplicate_workspace_;
  std::vector<WindowCorrespondence> correspondences_;
  CorrespondenceWorkspace correspondence_workspace_;
  std::vector<RangedWindow> ranged_in_, ranged_out_;
};

// The rig's focal length in pixels along x, for disparity bounds:
// (W/2) / tan(hfov/2), or M2's fx when calibrated.
double RigFocalLengthPx(const Rig& rig);

}  // namespace raven
