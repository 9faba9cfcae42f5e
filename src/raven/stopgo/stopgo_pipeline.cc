#include "raven/stopgo/stopgo_pipeline.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include "raven/pipeline/raven_pipeline.h"  // RigFocalLengthPx

namespace raven::stopgo {
namespace {

using Clock = std::chrono::steady_clock;

double MsSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

}  // namespace

std::string StopGoPipelineOptions::Check() const {
  if (features.scheme != ContrastScheme::kFullContrast && features.scheme != ContrastScheme::kColourContrast)
    return std::string("features.scheme: must be full or colour (A.2), got ") +
           ContrastSchemeName(features.scheme);
  if (std::string e = features.Check(); !e.empty()) return "features." + e;
  // A negative bound means "from min_range_m" (set in the constructor);
  // check the other fields as if the bound were the minimum.
  CorrespondenceOptions c = correspondence;
  if (c.max_disparity_px < 0) c.max_disparity_px = std::max(c.min_disparity_px, 0);
  if (std::string e = c.Check(); !e.empty()) return "correspondence." + e;
  if (!(min_range_m > 0) || !std::isfinite(min_range_m)) return "min_range_m: must be > 0";
  if (std::string e = validation.Check(); !e.empty()) return "validation." + e;
  if (std::string e = clustering.Check(); !e.empty()) return "clustering." + e;
  return {};
}

StopGoPipeline::StopGoPipeline(const Rig& rig, const StopGoPipelineOptions& options)
    : rig_(rig), options_(options) {
  if (const std::string e = rig.Check(); !e.empty()) throw std::invalid_argument("rig: " + e);
  if (const std::string e = options.Check(); !e.empty())
    throw std::invalid_argument("stopgo options: " + e);
  geometry_ = MakeStereoGeometry(rig);
  const double max_disparity = RigFocalLengthPx(rig) * rig.baseline_m / options_.min_range_m;
  if (options_.correspondence.max_disparity_px < 0 ||
      options_.correspondence.max_disparity_px > max_disparity) {
    options_.correspondence.max_disparity_px = static_cast<int>(std::ceil(max_disparity));
  }
  if (options_.clustering_for_width) {
    const ClusteringOptions scaled = ClusteringOptions::ForImageWidth(rig.image_width);
    options_.clustering.min_features = scaled.min_features;
    options_.clustering.min_link_gap_px = scaled.min_link_gap_px;
  }
  if (options_.correspondence.max_disparity_px < options_.correspondence.min_disparity_px)
    throw std::invalid_argument("stopgo options: min_range_m " + std::to_string(options_.min_range_m) +
                                " gives a largest disparity below min_disparity_px");
  // The rectangle's centre is placed by the rig's geometry (A.5); the
  // validation has already applied the world limits to the points, so the
  // mapping rejects nothing of its own (Stop&Go knows no camera height).
  mapping_.reject_road_surface = false;
  mapping_.min_z_m = 1e-6;
  mapping_.max_z_m = 1e12;
  mapping_.max_abs_x_m = 1e12;
  mapping_.max_y_m = 1e12;
  mapping_.min_disparity_px = 0.0;  // its own world limits (A.4) validated the points already
  mapping_.below_ground_px = 0.0;
}

void StopGoPipeline::Process(const cv::Mat& left, const cv::Mat& right, PipelineFrameResult& result) {
  const Clock::time_point start = Clock::now();
  CheckPipelineInput("StopGoPipeline", rig_, left, right);
  result.detections.clear();
  result.counts = PipelineCounts{};
  StageTimings& t = result.timings;
  t = StageTimings{};
  stats_ = StopGoFrameStats{};

  Clock::time_point stage = Clock::now();
  const MatchedPair pair =
      RectifyIfCalibrated(*geometry_, left, right, left_rectified_, right_rectified_);
  left_used_ = pair.left;
  right_used_ = pair.right;
  t.rectify_ms = MsSince(stage);

  // A.2: both images through the same classifier, then Figure A.2's tables.
  stage = Clock::now();
  stats_.right_features = ExtractContrastFeatures(*right_used_, options_.features, right_features_,
                                                  contrast_workspace_);
  stats_.left_features = ExtractContrastFeatures(*left_used_, options_.features, left_features_,
                                                 contrast_workspace_);
  right_table_.Build(right_features_);
  left_table_.Build(left_features_);
  result.counts.features = stats_.right_features.feature_count + stats_.left_features.feature_count;
  t.features_ms = MsSince(stage);

  // A.3.
  stage = Clock::now();
  stats_.correspondence = CorrespondFeatures(right_table_, left_table_, options_.correspondence,
                                             matches_, correspondence_workspace_);
  result.counts.corresponded = stats_.correspondence.matched;
  result.counts.rejected_error = stats_.correspondence.erroneous;
  result.counts.rejected_no_room = stats_.correspondence.unpaired;
  t.correspondence_ms = MsSince(stage);

  // Every match located (3.7), then A.4.
  stage = Clock::now();
  points_.clear();
  for (const FeatureMatch& m : matches_) {
    const Triangulation tri = geometry_->Triangulate(m.right_column, m.row, m.disparity_px());
    if (tri.status != TriangulationStatus::kOk) {
      ++stats_.triangulation_failures;
      continue;
    }
    FeaturePoint p;
    p.column = m.right_column;
    p.row = m.row;
    p.disparity_px = static_cast<int16_t>(m.disparity_px());
    p.x_m = static_cast<float>(tri.point_m.x());
    p.y_m = static_cast<float>(tri.point_m.y());
    p.z_m = static_cast<float>(tri.point_m.z());
    points_.push_back(p);
  }
  stats_.validation = ValidatePoints(points_, options_.validation, validation_workspace_);
  result.counts.rejected_world = stats_.validation.removed_world;
  result.counts.rejected_road = stats_.validation.removed_ground;
  result.counts.rejected_infinite = stats_.triangulation_failures;
  t.depth_ms = MsSince(stage);

  // A.5.
  stage = Clock::now();
  stats_.clustering = ClusterByRange(points_, right_used_->size(), geometry_->rig().baseline_m,
                                     options_.clustering, objects_, clustering_workspace_);
  result.counts.windows = stats_.clustering.objects;
  for (const RangeObject& o : objects_) {
    // "The calculated distance is applied to the center pixel of the
    // bounding rectangle" (A.5): the mean disparity at the rectangle's centre.
    const cv::Rect2d box(o.rect.x, o.rect.y, o.rect.width, o.rect.height);
    const MappedWindow m = MapWindow(*geometry_, box, o.mean_disparity_px, mapping_);
    if (!m.ok()) {
      ++stats_.rejected_mapping;
      continue;
    }
    Detection d;
    d.bbox = BoxPx{box.x, box.y, box.width, box.height};
    d.disparity_px = o.mean_disparity_px;
    d.position_m = {m.position_m.x(), m.position_m.y(), m.position_m.z()};
    d.size_m = {m.width_m, m.height_m};
    // Score: the object's support, features / (features + 4 * min_features):
    // 0.2 at the smallest object, 0.5 at four times that, -> 1 with many.
    const double k = 4.0 * options_.clustering.min_features;
    d.score = o.features / (o.features + k);
    result.detections.push_back(std::move(d));
  }
  result.counts.detections = static_cast<int>(result.detections.size());
  t.zoom_ms = MsSince(stage);
  t.total_ms = MsSince(start);
}

}  // namespace raven::stopgo
