#include "raven/pipeline/raven_pipeline.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace raven {
namespace {

using Clock = std::chrono::steady_clock;

double MsSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

}  // namespace

std::string RavenPipelineOptions::Check() const {
  if (std::string e = registration.Check(); !e.empty()) return "registration." + e;
  if (!(auto_min_correction_px >= 0)) return "auto_min_correction_px: must be >= 0";
  if (std::string e = features.Check(); !e.empty()) return "features." + e;
  if (!zoom_for_width)
    if (std::string e = zoom.Check(); !e.empty()) return "zoom." + e;
  if (std::string e = window_fit.Check(); !e.empty()) return "window_fit." + e;
  if (std::string e = subpixel_edges.Check(); !e.empty()) return "subpixel_edges." + e;
  if (std::string e = correspondence.Check(); !e.empty()) return "correspondence." + e;
  if (!(min_range_m > 0)) return "min_range_m: must be > 0";
  if (std::string e = road_patch.Check(); !e.empty()) return "road_patch." + e;
  if (std::string e = depth_edge.Check(); !e.empty()) return "depth_edge." + e;
  if (std::string e = left_right.Check(); !e.empty()) return "left_right." + e;
  if (std::string e = patch_check.Check(); !e.empty()) return "patch_check." + e;
  if (!(duplicate_iou >= 0 && duplicate_iou <= 1)) return "duplicate_iou: must be in [0, 1]";
  if (!(zoom_bin_fraction > 0 && zoom_bin_fraction <= 1)) return "zoom_bin_fraction: must be in (0, 1]";
  if (!fuse_for_width)
    if (std::string e = fuse.Check(); !e.empty()) return "fuse." + e;
  if (std::string e = depth.Check(); !e.empty()) return "depth." + e;
  return {};
}

double RigFocalLengthPx(const Rig& rig) {
  if (rig.calibration) return rig.calibration->M2.at<double>(0, 0);
  return 0.5 * rig.image_width / std::tan(0.5 * rig.hfov_deg * std::numbers::pi / 180.0);
}

RavenPipeline::RavenPipeline(const Rig& rig, const RavenPipelineOptions& options)
    : rig_(rig), options_(options), registrar_(options.registration) {
  if (const std::string e = rig.Check(); !e.empty()) throw std::invalid_argument("rig: " + e);
  if (const std::string e = options.Check(); !e.empty())
    throw std::invalid_argument("pipeline options: " + e);
  geometry_ = MakeStereoGeometry(rig);
  if (options_.zoom_for_width) {
    // Scale the size-dependent fields; keep the caller's choice of methods.
    HistogramZoomOptions scaled = HistogramZoomOptions::ForImageWidth(rig.image_width);
    scaled.bin_px = std::max(2, static_cast<int>(std::lround(options_.zoom_bin_fraction *
                                                              rig.image_width)));
    scaled.edge_band_px = std::min(scaled.edge_band_px, scaled.bin_px);
    scaled.min_window_px = std::min(scaled.min_window_px, scaled.bin_px);
    scaled.merge = options_.zoom.merge;
    scaled.bin_threshold_per_px = options_.zoom.bin_threshold_per_px;
    scaled.shrink = options_.zoom.shrink;
    scaled.offset_grid = options_.zoom.offset_grid;
    scaled.keep_trace = options_.zoom.keep_trace;
    options_.zoom = scaled;
  }
  // The fit's edge test is the zoom's (3.5), at the zoom's scale.
  options_.window_fit.edge_band_px = options_.zoom.edge_band_px;
  options_.window_fit.min_edge_density = options_.zoom.min_edge_density;
  options_.window_fit.min_each_edge_density = options_.zoom.min_each_edge_density;
  if (options_.fuse_for_width) options_.fuse = FuseOptions::ForImageWidth(rig.image_width);
  // Disparity search bound from the nearest range of interest.
  const double max_disparity = RigFocalLengthPx(rig) * rig.baseline_m / options_.min_range_m;
  if (options_.correspondence.max_disparity_px < 0 ||
      options_.correspondence.max_disparity_px > max_disparity) {
    options_.correspondence.max_disparity_px = static_cast<int>(std::ceil(max_disparity));
  }
}

void RavenPipeline::Process(const cv::Mat& left, const cv::Mat& right,
                            PipelineFrameResult& result) {
  const Clock::time_point start = Clock::now();
  CheckPipelineInput("RavenPipeline", rig_, left, right);
  result.detections.clear();
  result.counts = PipelineCounts{};
  StageTimings& t = result.timings;
  t = StageTimings{};

  Clock::time_point stage = Clock::now();
  const MatchedPair pair =
      RectifyIfCalibrated(*geometry_, left, right, left_rectified_, right_rectified_);
  left_used_ = pair.left;
  right_used_ = pair.right;
  t.rectify_ms = MsSince(stage);

  // Registration preprocessing (3.4): estimate the vertical shift and roll
  // of the left image and remove them before anything reads it.
  stage = Clock::now();
  const cv::Matx23d* left_map = nullptr;
  RegistrationReport& reg = result.registration;
  reg = RegistrationReport{};
  const bool estimate =
      options_.preprocess == PreprocessMode::kOn ||
      (options_.preprocess == PreprocessMode::kAuto && !geometry_->NeedsRectification());
  if (estimate) {
    const RegistrationState& s = registrar_.Update(*left_used_, *right_used_);
    reg.ran = true;
    reg.estimated = s.estimated;
    reg.held = s.held;
    reg.confidence = s.frame.confidence;
    const double half = 0.5 * (left_used_->cols - 1);
    const double size = std::abs(s.shift_px) +
                        std::abs(std::tan(s.roll_deg * std::numbers::pi / 180)) * half +
                        std::abs(s.disparity_offset_px);
    const bool apply = s.have_good && (options_.preprocess == PreprocessMode::kOn ||
                                       size >= options_.auto_min_correction_px);
    if (apply) {
      reg.applied = true;
      reg.shift_px = s.shift_px;
      reg.roll_deg = s.roll_deg;
      reg.disparity_offset_px = s.disparity_offset_px;
      left_from_aligned_ =
          LeftFromAligned(s.shift_px, s.roll_deg, left_used_->size(), s.disparity_offset_px);
      if (options_.registration_apply == RegistrationApply::kWarp) {
        WarpLeftToAligned(*left_used_, left_from_aligned_, left_aligned_);
        left_used_ = &left_aligned_;
      } else {
        left_map = &left_from_aligned_;
      }
    }
  }
  t.registration_ms = MsSince(stage);

  stage = Clock::now();
  const ContrastResult contrast =
      ExtractContrastFeatures(*right_used_, options_.features, features_, contrast_workspace_);
  result.counts.features = contrast.feature_count;
  t.features_ms = MsSince(stage);

  stage = Clock::now();
  HistogramZoom(features_, right_used_->size(), options_.zoom, zoom_workspace_, zoom_);
  zoom_windows_.clear();
  for (const ZoomWindow& w : zoom_.windows) zoom_windows_.push_back(w.rect);
  zoom_rects_ = zoom_windows_;  // capacity kept: no allocation once warm
  const int first_fits = static_cast<int>(zoom_rects_.size());
  if (options_.fit_windows) {
    const FeatureIntegral* edge_features = options_.fit_edge_test ? &zoom_workspace_.integral : nullptr;
    FitWindowsToColourRegions(*right_used_, zoom_rects_, options_.window_fit, fits_, fit_workspace_,
                              edge_features);
    // Large windows' second colour regions go on beside the first fits
    // (with their face boxes, as below).
    FitSecondColourRegions(*right_used_, zoom_windows_, fits_, options_.window_fit, second_rects_,
                           second_of_, fit_workspace_, edge_features);
    // So do the first fits' alternative boxes: the face boxes of hybrid
    // regions that reached far past the face (max_hybrid_extension) and the
    // faint fits (faint_tolerance_ratio). Correspondence tells which is the
    // object.
    for (int i = 0; i < first_fits; ++i) AppendAlternativeBoxes(fits_[i], i, second_rects_, second_of_);
    zoom_rects_.insert(zoom_rects_.end(), second_rects_.begin(), second_rects_.end());
  }
  // The zoom window a (first or second) fit came from.
  const auto zoom_window_of = [&](int i) -> const ZoomWindow& {
    return zoom_.windows[i < first_fits ? i : second_of_[i - first_fits]];
  };
  // The windows that go on: all but (with fit_windows) the zoom windows on
  // nothing conspicuous (correspond_low_contrast_windows).
  order_.clear();
  for (int i = 0; i < static_cast<int>(zoom_rects_.size()); ++i) {
    if (options_.fit_windows && !options_.correspond_low_contrast_windows && i < first_fits &&
        fits_[i].status == WindowFitStatus::kLowContrast) {
      ++result.counts.low_contrast_dropped;
      continue;
    }
    order_.push_back(i);
  }
  window_rects_.clear();
  if (options_.duplicate_iou > 0) {
    // The thesis grid and the offset grid often zoom onto the same object:
    // keep the window with the most features of each near-duplicate set
    // (intersection over union >= duplicate_iou), so the object is
    // corresponded once.
    // std::sort with an index tie-break: deterministic like a stable sort,
    // without stable_sort's temporary buffer (no allocation per frame).
    std::sort(order_.begin(), order_.end(), [&](int a, int b) {
      const int fa = zoom_window_of(a).feature_count, fb = zoom_window_of(b).feature_count;
      return fa != fb ? fa > fb : a < b;
    });
    // Each window is compared only with the kept ones near it (a grid of
    // two-bin cells): all pairs cost 0.2 ms a frame at 160x120.
    result.counts.duplicates_dropped = DropNearDuplicateWindows(
        zoom_rects_, order_, options_.duplicate_iou, right_used_->size(),
        std::max(8, 2 * options_.zoom.bin_px), duplicate_workspace_, window_rects_, &window_source_);
  } else {
    window_source_.clear();
    for (const int i : order_) {
      window_rects_.push_back(zoom_rects_[i]);
      window_source_.push_back(i);
    }
  }
  // Whether a window is a colour region's box (a fit, a second fit, a face
  // or faint box), whose edges lie on the object's outline.
  const auto colour_box = [&](int window) {
    const int source = window_source_[window];
    return options_.fit_windows && (source >= first_fits || fits_[source].status == WindowFitStatus::kFitted);
  };
  result.counts.windows = static_cast<int>(window_rects_.size());
  t.zoom_ms = MsSince(stage);

  stage = Clock::now();
  CorrespondWindows(*left_used_, *right_used_, window_rects_, options_.correspondence,
                    correspondences_, correspondence_workspace_, left_map);
  ranged_in_.clear();
  for (size_t i = 0; i < correspondences_.size(); ++i) {
    const WindowCorrespondence& c = correspondences_[i];
    switch (c.status) {
      case CorrespondenceStatus::kAccepted: {
        ++result.counts.corresponded;
        RangedWindow r;
        r.rect = window_rects_[i];
        r.disparity_px = c.disparity_px;
        r.index = static_cast<int>(i);
        r.member_area_px = r.rect.area();
        ranged_in_.push_back(r);
        break;
      }
      case CorrespondenceStatus::kErrorTooHigh: ++result.counts.rejected_error; break;
      case CorrespondenceStatus::kAmbiguous: ++result.counts.rejected_ambiguous; break;
      case CorrespondenceStatus::kNoRoom: ++result.counts.rejected_no_room; break;
    }
  }
  if (options_.fuse_by_range) {
    FuseWindowsByRange(ranged_in_, options_.fuse, ranged_out_);
    result.counts.fused_away = static_cast<int>(ranged_in_.size() - ranged_out_.size());
  } else {
    ranged_out_ = ranged_in_;
  }
  t.correspondence_ms = MsSince(stage);

  stage = Clock::now();
  // Depth mapping's verdict, counted when it drops the window.
  const auto ranged = [&](const MappedWindow& m) {
    switch (m.status) {
      case RangeStatus::kOk: return true;
      case RangeStatus::kRoadSurface: ++result.counts.rejected_road; return false;
      case RangeStatus::kOutsideWorld: ++result.counts.rejected_world; return false;
      case RangeStatus::kParallelRays:
      case RangeStatus::kBehindRig: ++result.counts.rejected_infinite; return false;
    }
    return false;
  };
  for (const RangedWindow& r : ranged_out_) {
    cv::Rect2d box(r.rect.x, r.rect.y, r.rect.width, r.rect.height);
    double disparity_px = r.disparity_px;
    MappedWindow m = MapWindow(*geometry_, box, disparity_px, options_.depth);
    if (!ranged(m)) continue;
    if (IsRoadPatch(*left_used_, *right_used_, r.rect, r.disparity_px, geometry_->rig().baseline_m,
                    geometry_->rig().camera_height_m, options_.road_patch, options_.correspondence,
                    correspondence_workspace_, left_map)) {
      ++result.counts.rejected_road;
      continue;
    }
    // A window across a depth edge is the half its match came from, at that
    // half's own disparity and range.
    const DepthEdgeSplit split = SplitAtDepthEdge(*left_used_, *right_used_, r.rect, r.disparity_px,
                                                  options_.depth_edge, options_.correspondence,
                                                  correspondence_workspace_, left_map);
    if (split.straddles) {
      ++result.counts.depth_edge_splits;
      box = cv::Rect2d(split.half.x, split.half.y, split.half.width, split.half.height);
      disparity_px = split.disparity_px;
      m = MapWindow(*geometry_, box, disparity_px, options_.depth);
      if (!ranged(m)) continue;
    }
    const cv::Rect reported(static_cast<int>(box.x), static_cast<int>(box.y), static_cast<int>(box.width),
                            static_cast<int>(box.height));
    // A window whose interior matches at another range was matched by its
    // borders (sky between two trees).
    if (!InteriorAgrees(*left_used_, *right_used_, reported, disparity_px, options_.depth_edge,
                        options_.correspondence, correspondence_workspace_, left_map)) {
      ++result.counts.rejected_interior;
      continue;
    }
    // The window's pixels must match the left image clearly better at its
    // disparity than at its band's rival (a band can match where the pixels
    // do not). A reported box other than the corresponded window (a half
    // split off at a depth edge, a fused block) has its own band and rival.
    if (options_.patch_check.enabled) {
      const WindowCorrespondence own =
          reported == window_rects_[r.index]
              ? correspondences_[r.index]
              : CorrespondWindow(*left_used_, *right_used_, reported, options_.correspondence,
                                 correspondence_workspace_.balance, correspondence_workspace_, left_map);
      if (!PatchAgrees(*left_used_, *right_used_, reported, disparity_px, own, options_.patch_check,
                       correspondence_workspace_, left_map)) {
        ++result.counts.rejected_patch;
        continue;
      }
    }
    // Matched back from the left image, what the window's match shows must
    // not lie farther than the window was found (an occluded background).
    if (!IsLeftRightConsistent(*left_used_, *right_used_, reported, disparity_px, options_.left_right,
                               options_.correspondence, correspondence_workspace_, left_map)) {
      ++result.counts.rejected_left_right;
      continue;
    }
    // A colour region's box, reported as fitted: its size (and centre) from
    // its edges placed between pixels (cluster/subpixel_edges.h). The box
    // reported stays in whole pixels.
    if (options_.subpixel_edges.enabled && !split.straddles && reported == window_rects_[r.index] &&
        colour_box(r.index)) {
      const SubpixelEdges edges = RefineWindowEdges(*right_used_, reported, options_.subpixel_edges);
      if (edges.edges_moved > 0) {
        const MappedWindow refined = MapWindow(*geometry_, edges.box, disparity_px, options_.depth);
        if (refined.status == RangeStatus::kOk) m = refined;
      }
    }
    Detection d;
    d.bbox = BoxPx{box.x, box.y, box.width, box.height};
    d.disparity_px = disparity_px;
    d.position_m = {m.position_m.x(), m.position_m.y(), m.position_m.z()};
    d.size_m = {m.width_m, m.height_m};
    // Score: how well the bands matched and how unique the match was; the
    // representative member's correspondence for fused windows, the whole
    // window's for a half split off at a depth edge.
    const WindowCorrespondence& c = correspondences_[r.index];
    const double match_quality =
        std::clamp(1.0 - c.error / options_.correspondence.max_error, 0.0, 1.0);
    d.score = match_quality * (1.0 - 0.5 * c.uniqueness_ratio);
    result.detections.push_back(std::move(d));
  }
  result.counts.detections = static_cast<int>(result.detections.size());
  t.depth_ms = MsSince(stage);
  t.total_ms = MsSince(start);
}

}  // namespace raven
