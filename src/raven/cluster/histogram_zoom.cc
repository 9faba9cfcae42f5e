#include "raven/cluster/histogram_zoom.h"

#include <cmath>
#include <stdexcept>

namespace raven {
namespace {

std::string Num(double v) {
  std::string s = std::to_string(v);
  s.erase(s.find_last_not_of('0') + 1);  // 0.750000 -> 0.75
  if (!s.empty() && s.back() == '.') s.pop_back();
  return s;
}

bool FiniteNonNegative(double v) { return std::isfinite(v) && v >= 0; }

// Where the bins of the two grids lie. Grid 0 (the thesis's) starts at
// pixel 0; grid 1 at half a bin, so its bins straddle grid 0's borders.
// Bin (c, r) of grid g is flat index first[g] + r * cols[g] + c.
struct GridLayout {
  int bin_px = 0;
  int num_grids = 1;
  std::array<int, 2> origin{};
  std::array<int, 2> cols{}, rows{}, first{};
  int total = 0;

  GridLayout(cv::Size size, int bin, bool offset_grid) : bin_px(bin) {
    num_grids = offset_grid ? 2 : 1;
    origin = {0, bin / 2};
    for (int g = 0; g < num_grids; ++g) {
      const int w = size.width - origin[g], h = size.height - origin[g];
      cols[g] = w > 0 ? (w + bin - 1) / bin : 0;
      rows[g] = h > 0 ? (h + bin - 1) / bin : 0;
      if (cols[g] == 0 || rows[g] == 0) cols[g] = rows[g] = 0;
      first[g] = total;
      total += cols[g] * rows[g];
    }
  }
};

// Pixel -> bin column / row lookups: the histogram pass then costs two
// loads per point and grid instead of two integer divisions.
void EnsureTables(cv::Size size, const GridLayout& layout, HistogramZoomWorkspace& ws) {
  if (ws.size_for_tables == size && ws.bin_px_for_tables == layout.bin_px &&
      ws.bin_of_x.size() == 2 * static_cast<size_t>(size.width))
    return;
  ws.bin_of_x.assign(2 * static_cast<size_t>(size.width), -1);
  ws.bin_of_y.assign(2 * static_cast<size_t>(size.height), -1);
  for (int g = 0; g < 2; ++g) {
    const int origin = g == 0 ? 0 : layout.bin_px / 2;
    for (int x = origin; x < size.width; ++x)
      ws.bin_of_x[g * size.width + x] = (x - origin) / layout.bin_px;
    for (int y = origin; y < size.height; ++y)
      ws.bin_of_y[g * size.height + y] = (y - origin) / layout.bin_px;
  }
  ws.size_for_tables = size;
  ws.bin_px_for_tables = layout.bin_px;
}

// Step 4 of 3.5 for one seed window (the exact iteration is described in
// histogram_zoom.h). Returns the outcome; on kAccepted `rect` is the final
// window and `densities` its edge densities.
template <class Counter>
ZoomOutcome ZoomFromSeed(const Counter& counter, const HistogramZoomOptions& o, cv::Rect& rect,
                         EdgeDensities& densities, int& iterations, std::vector<cv::Rect>* trace) {
  if (trace) trace->push_back(rect);
  for (;;) {
    ++iterations;
    // a. Tighten to the features' bounding box (only empty margins go).
    const cv::Rect box = counter.BoundingBox(rect);
    if (box.width <= 0 || box.height <= 0) return ZoomOutcome::kEmpty;
    if (box != rect) {
      rect = box;
      if (trace) trace->push_back(rect);
    }
    // b. Too small: a false detection (3.5).
    if (rect.width < o.min_window_px || rect.height < o.min_window_px)
      return ZoomOutcome::kTooSmall;
    // c. Met collectively (3.5), and each edge its floor and not detached
    // (beyond the thesis: a stray cluster is no edge).
    densities = ComputeEdgeDensities(counter, rect, o.edge_band_px, /*find_detached=*/false);
    const bool collective_ok = densities.collective >= o.min_edge_density;
    std::array<bool, 4> failing{};
    bool any_failing = false;
    for (int k = 0; k < 4; ++k) {
      failing[k] = densities.density[k] < o.min_each_edge_density ||
                   (!collective_ok && densities.density[k] < o.min_edge_density);
      any_failing = any_failing || failing[k];
    }
    if (!any_failing && o.detached_edges_fail) {
      // Passed on densities: only now look for stray clusters posing as
      // edges (4 more counts, paid by the few windows that get this far).
      FindDetachedEdges(counter, rect, o.edge_band_px, densities);
      failing = densities.detached;
      for (int k = 0; k < 4; ++k) any_failing = any_failing || failing[k];
    }
    if (!any_failing) return ZoomOutcome::kAccepted;
    // d. Eliminate the points of failing edges: below the collective minimum
    // while the collective test fails (some edge must be: the collective
    // density is the length-weighted mean of the four), below the per-edge
    // floor, or detached. The weakest is chosen by the measured density: of
    // a line and a stray pair both detached, the pair.
    int weakest_failing = -1;
    for (int k = 0; k < 4; ++k)
      if (failing[k] &&
          (weakest_failing < 0 || densities.density[k] < densities.density[weakest_failing]))
        weakest_failing = k;
    std::array<bool, 4> move{};
    if (o.shrink == ShrinkRule::kWeakestEdge) {
      move[weakest_failing] = true;
    } else {
      move = failing;
    }
    int x0 = rect.x, y0 = rect.y, x1 = rect.x + rect.width, y1 = rect.y + rect.height;
    if (move[kEdgeTop]) y0 += o.shrink_step_px;
    if (move[kEdgeBottom]) y1 -= o.shrink_step_px;
    if (move[kEdgeLeft]) x0 += o.shrink_step_px;
    if (move[kEdgeRight]) x1 -= o.shrink_step_px;
    rect = cv::Rect(x0, y0, std::max(0, x1 - x0), std::max(0, y1 - y0));
    if (trace) trace->push_back(rect);
    if (rect.width < o.min_window_px || rect.height < o.min_window_px)
      return ZoomOutcome::kTooSmall;  // the snap in (a) could only shrink it further
  }
}

template <class Counter>
void Zoom(const FeatureSet& features, cv::Size size, const HistogramZoomOptions& o,
          const Counter& counter, HistogramZoomWorkspace& ws, HistogramZoomResult& result) {
  const GridLayout layout(size, o.bin_px, o.offset_grid);
  EnsureTables(size, layout, ws);

  HistogramZoomStats& stats = result.stats;
  stats = HistogramZoomStats{};
  stats.features = static_cast<int>(features.points.size());
  stats.grid_bins = cv::Size(layout.cols[0], layout.rows[0]);
  stats.bins = layout.total;
  stats.bin_threshold = static_cast<int>(std::floor(o.bin_threshold_per_px * o.bin_px));
  result.windows.clear();
  result.trace.clear();

  // 1. The 2-D histogram, with coordinate sums for the mean centres.
  ws.bin_count.assign(layout.total, 0);
  ws.bin_sum_x.assign(layout.total, 0);
  ws.bin_sum_y.assign(layout.total, 0);
  const int* bin_of_x = ws.bin_of_x.data();
  const int* bin_of_y = ws.bin_of_y.data();
  for (int g = 0; g < layout.num_grids; ++g) {
    const int* bx_of = bin_of_x + g * size.width;
    const int* by_of = bin_of_y + g * size.height;
    int* count = ws.bin_count.data() + layout.first[g];
    int64_t* sum_x = ws.bin_sum_x.data() + layout.first[g];
    int64_t* sum_y = ws.bin_sum_y.data() + layout.first[g];
    const int cols = layout.cols[g];
    for (const cv::Point& p : features.points) {  // inside: checked by Build
      const int bx = bx_of[p.x], by = by_of[p.y];
      if (bx < 0 || by < 0) continue;  // offset grid: the half-bin margin
      const int b = by * cols + bx;
      ++count[b];
      sum_x[b] += p.x;
      sum_y[b] += p.y;
    }
  }

  // 2-4. Selected bins -> mean centre -> bin-size window -> zoom.
  ws.candidates.clear();
  const cv::Rect image(0, 0, size.width, size.height);
  for (int g = 0; g < layout.num_grids; ++g) {
    for (int r = 0; r < layout.rows[g]; ++r) {
      for (int c = 0; c < layout.cols[g]; ++c) {
        const int b = layout.first[g] + r * layout.cols[g] + c;
        const int n = ws.bin_count[b];
        if (n <= stats.bin_threshold) continue;
        ++stats.bins_over_threshold;
        const double mean_x = static_cast<double>(ws.bin_sum_x[b]) / n;
        const double mean_y = static_cast<double>(ws.bin_sum_y[b]) / n;
        // Centred on the mean: pixel centres of a bin_px-wide window at x0
        // average x0 + (bin_px - 1) / 2.
        const double half = (o.bin_px - 1) * 0.5;
        cv::Rect rect = cv::Rect(static_cast<int>(std::lround(mean_x - half)),
                                 static_cast<int>(std::lround(mean_y - half)), o.bin_px, o.bin_px) &
                        image;
        ZoomTrace* trace = nullptr;
        if (o.keep_trace) {
          trace = &result.trace.emplace_back();
          trace->grid = g;
          trace->bin = cv::Point(c, r);
          trace->bin_features = n;
          trace->mean_centre = cv::Point2d(mean_x, mean_y);
        }
        EdgeDensities densities;
        const ZoomOutcome outcome = ZoomFromSeed(counter, o, rect, densities, stats.iterations,
                                                 trace ? &trace->windows : nullptr);
        if (trace) trace->outcome = outcome;
        switch (outcome) {
          case ZoomOutcome::kAccepted: {
            ++stats.accepted;
            ZoomWindow& w = ws.candidates.emplace_back();
            w.rect = rect;
            w.feature_count = counter.Count(rect);
            w.edge_density = densities.collective;
            w.grid = g;
            w.bin = cv::Point(c, r);
            w.merged = 1;
            break;
          }
          case ZoomOutcome::kTooSmall:
            ++stats.rejected_too_small;
            break;
          case ZoomOutcome::kEmpty:
            ++stats.rejected_empty;
            break;
        }
      }
    }
  }

  // 5. Overlapping windows (3.5 union, or 4.5.1 keep-largest), then the
  // counts of the final rects.
  MergeOverlappingWindows(o.merge, ws.candidates, stats.merge);
  for (ZoomWindow& w : ws.candidates) {
    w.feature_count = counter.Count(w.rect);
    w.edge_density = ComputeEdgeDensities(counter, w.rect, o.edge_band_px).collective;
    result.windows.push_back(w);
  }
}

void CheckInputs(cv::Size image_size, const HistogramZoomOptions& options) {
  if (const std::string error = options.Check(); !error.empty())
    throw std::invalid_argument("HistogramZoom: " + error);
  if (image_size.width <= 0 || image_size.height <= 0)
    throw std::invalid_argument("HistogramZoom: empty image size " +
                                std::to_string(image_size.width) + "x" +
                                std::to_string(image_size.height));
}

}  // namespace

const char* ShrinkRuleName(ShrinkRule rule) {
  switch (rule) {
    case ShrinkRule::kWeakestEdge:
      return "weakest-edge";
    case ShrinkRule::kAllWeakEdges:
      return "all-weak-edges";
  }
  return "unknown";
}

const char* ZoomOutcomeName(ZoomOutcome outcome) {
  switch (outcome) {
    case ZoomOutcome::kAccepted:
      return "accepted";
    case ZoomOutcome::kTooSmall:
      return "too-small";
    case ZoomOutcome::kEmpty:
      return "empty";
  }
  return "unknown";
}

std::string HistogramZoomOptions::Check() const {
  // The prefix as a std::string only on the error paths: Check() runs every
  // frame and must not allocate when the options are valid.
  const auto p = [] { return std::string("HistogramZoomOptions."); };
  if (bin_px < 2) return p() + "bin_px must be >= 2 pixels, got " + std::to_string(bin_px);
  if (!FiniteNonNegative(bin_threshold_per_px))
    return p() + "bin_threshold_per_px must be finite and >= 0, got " + Num(bin_threshold_per_px);
  if (edge_band_px < 1 || edge_band_px > bin_px)
    return p() + "edge_band_px must be in [1, bin_px = " + std::to_string(bin_px) + "], got " +
           std::to_string(edge_band_px);
  if (!FiniteNonNegative(min_edge_density))
    return p() + "min_edge_density must be finite and >= 0, got " + Num(min_edge_density);
  if (!FiniteNonNegative(min_each_edge_density))
    return p() + "min_each_edge_density must be finite and >= 0, got " + Num(min_each_edge_density);
  if (min_window_px < 1 || min_window_px > bin_px)
    return p() + "min_window_px must be in [1, bin_px = " + std::to_string(bin_px) +
           "] (larger rejects every window), got " + std::to_string(min_window_px);
  if (shrink_step_px < 1)
    return p() + "shrink_step_px must be >= 1 pixel, got " + std::to_string(shrink_step_px);
  if (shrink != ShrinkRule::kWeakestEdge && shrink != ShrinkRule::kAllWeakEdges)
    return p() + "shrink is not a ShrinkRule value (" + std::to_string(static_cast<int>(shrink)) +
           ")";
  if (merge != OverlapMerge::kUnion && merge != OverlapMerge::kKeepLargest &&
      merge != OverlapMerge::kNone)
    return p() + "merge is not an OverlapMerge value (" + std::to_string(static_cast<int>(merge)) +
           ")";
  return {};
}

HistogramZoomOptions HistogramZoomOptions::ForImageWidth(int width_px) {
  if (width_px <= 0)
    throw std::invalid_argument("HistogramZoomOptions::ForImageWidth: width must be > 0, got " +
                                std::to_string(width_px));
  HistogramZoomOptions o;
  const double scale = width_px / 160.0;
  const auto scaled = [scale](int v, int lowest) {
    return std::max(lowest, static_cast<int>(std::lround(v * scale)));
  };
  o.bin_px = scaled(o.bin_px, 2);
  o.edge_band_px = std::min(scaled(o.edge_band_px, 1), o.bin_px);
  o.shrink_step_px = scaled(o.shrink_step_px, 1);
  o.min_window_px = std::min(o.min_window_px, o.bin_px);
  return o;
}

void HistogramZoom(const FeatureSet& features, cv::Size image_size,
                   const HistogramZoomOptions& options, HistogramZoomWorkspace& workspace,
                   HistogramZoomResult& result) {
  CheckInputs(image_size, options);
  workspace.integral.Build(features.points, image_size);  // validates the points
  Zoom(features, image_size, options, workspace.integral, workspace, result);
}

HistogramZoomResult HistogramZoom(const FeatureSet& features, cv::Size image_size,
                                  const HistogramZoomOptions& options) {
  HistogramZoomWorkspace workspace;
  HistogramZoomResult result;
  HistogramZoom(features, image_size, options, workspace, result);
  return result;
}

HistogramZoomResult HistogramZoomReference(const FeatureSet& features, cv::Size image_size,
                                           const HistogramZoomOptions& options) {
  CheckInputs(image_size, options);
  HistogramZoomWorkspace workspace;
  // Built only to validate the points exactly as the fast path does; every
  // count below loops over the points instead.
  workspace.integral.Build(features.points, image_size);
  HistogramZoomResult result;
  const ReferenceFeatureCounter counter(features.points, image_size);
  Zoom(features, image_size, options, counter, workspace, result);
  return result;
}

}  // namespace raven
