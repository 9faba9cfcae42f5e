// Histogram zooming: feature clustering on the right image (thesis 3.5;
// results 4.3.2, Figures 4.3-4.5; remedies 4.3.3, 4.5.1).
//
//  1. Divide the image in grid fashion and take a 2-D histogram of the
//     contrast feature points per bin.
//  2. Bins whose count exceeds a threshold are considered further.
//  3. For each selected bin, the mean geometric centre of its features; a
//     window of the bin's size centred there (clipped to the image).
//  4. Zoom with the EDGE DENSITY heuristic: edge density = features within a
//     small distance of an edge (inside the window) / length of that edge.
//     Windows are reduced iteratively - edge points eliminated where their
//     edge is below the minimum density - until the minimum density is met
//     COLLECTIVELY by all edges, or until the window is below the minimum
//     size: then it is "disregarded as a false detection".
//  5. Overlapping windows are unioned; each window is a potential object.
//
// What exactly one shrink iteration does (the thesis gives the idea, not
// the arithmetic) - see ZoomFromSeed in histogram_zoom.cc:
//  a. Tighten the window to the bounding box of its features. Only empty
//     margins go, so no feature is lost and every density can only rise;
//     with it, eliminating a sparse edge's points lands the edge directly on
//     the next feature inward instead of crawling through empty pixels.
//  b. Below min_window_px in width or height -> rejected (false detection).
//  c. Edge densities (EdgeDensities). Stop (accepted) when the collective
//     density >= min_edge_density and, beyond the thesis, every single edge
//     >= min_each_edge_density (0 = the thesis's collective test alone);
//     a window that passes is then checked for detached edges
//     (detached_edges_fail), which fail.
//  d. Otherwise move failing edges inward by shrink_step_px (ShrinkRule):
//     an edge fails when it is below min_edge_density while the collective
//     test fails, or below its floor, or (the tests passed) detached.
//     Repeat. The window shrinks by >= 1 px per iteration, so the loop ends
//     within (bin width + bin height) / step iterations.
//
// The defaults were chosen on synthetic scenes (rectangles, discs,
// triangles with texture; clutter patches; noise - the HistogramZoomAccuracy
// test): against the literal thesis method (collective test only, one grid)
// they find 95% of the targets instead of 87%, 92% within 2 px of the true
// box instead of 64%, with fewer false windows (160x120, 400 scenes). The
// end-to-end evaluation (sim + eval) has the last word.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "raven/cluster/feature_integral.h"
#include "raven/cluster/window_merge.h"
#include "raven/features/feature_set.h"

namespace raven {

// Which edges step 4 moves inward when the window does not yet pass.
enum class ShrinkRule {
  kAllWeakEdges,  // every failing edge at once - the literal reading of 3.5
                  // ("edge points are chosen for elimination if the edge
                  // ... does not exceed" the minimum)
  kWeakestEdge,   // only the failing edge with the lowest density (ties:
                  // top, bottom, left, right), then re-measure: gentler
                  // (shrinking one sparse edge raises the others' densities,
                  // their length shrinks, their features stay), but up to
                  // 4x the iterations
};

const char* ShrinkRuleName(ShrinkRule rule);  // "weakest-edge", "all-weak-edges"

struct HistogramZoomOptions {
  // Side of the square histogram bins, pixels. 16 = 1/10 of the thesis's
  // 160-px width: the size of a target at mid range (the SUV, ~1.8 m, at
  // 15-20 m is 13-18 px with the 57-degree cameras; a 0.75 m sign at
  // 7-10 m), so one bin holds most of one target (3.5: the new window "has
  // the same size as each histogram bin"). Scales with the width
  // (ForImageWidth: 128 px at 1280x720). The last column/row of bins may
  // be partial (120 / 16 = 7.5 rows).
  int bin_px = 16;
  // A bin is selected when its feature count EXCEEDS bin_threshold_per_px *
  // bin_px (8 at 160x120). Per pixel of bin side, because a target's
  // contrast features lie mostly on its outline, whose length grows with
  // the side, not the area: the same value works at every resolution. 0.5
  // by the synthetic measurements (HistogramZoomAccuracy test): 0.75 missed
  // more small far targets (4-6 px: ~16-20 outline features, split over
  // bins), with about the same false windows; background noise gives 1-3
  // features per bin.
  double bin_threshold_per_px = 0.5;
  // Features within this distance of an edge count for its edge density,
  // pixels: a band edge_band_px wide inside the window along each edge.
  // 2: contrast features of a blurred edge come in groups of two (4.3.1).
  // Scales with the width.
  int edge_band_px = 2;
  // Minimum collective edge density: (sum over the four edges of their
  // near-edge features) / (perimeter), features per pixel of edge length.
  // 0.5: a target outline gives about one feature per pixel along each edge
  // (more with texture), background texture ~0.1-0.3 per pixel in a 2-px
  // band; non-rectangular targets (octagon, circle, triangle) touch their
  // bounding box along only part of each edge and land at ~0.6-1.0.
  double min_edge_density = 0.5;
  // Beyond the thesis: the minimum density of EACH edge for a window to be
  // accepted, features per pixel. The collective test alone accepts a
  // window stretched to a lone stray feature (one edge near 0, the other
  // three still strong), which inflates the target's size - the dimensional
  // errors of 4.5.1. 0.25 lets a triangle's apex edge pass. 0 = thesis.
  double min_each_edge_density = 0.25;
  // Beyond the thesis: a DETACHED edge (EdgeDensities::detached - its band's
  // features separated from the rest of the window by an empty strip as
  // wide as the band) fails whatever its density, so a window is not
  // accepted while stretched to a stray pair of points that happens to make
  // the density floor. Off = thesis.
  bool detached_edges_fail = true;
  // Windows narrower or lower than this are rejected as false detections,
  // pixels. 4: below that, a size is +-25% quantisation and too few
  // columns remain for colour cross correspondence (3.6). A pixel quantity,
  // NOT scaled with the resolution (larger images see farther; 4.7: "optical
  // resolution limits the far range").
  int min_window_px = 4;
  // How far a failing edge moves inward per iteration, pixels (then step a
  // snaps it to the next feature). 1: the gentlest elimination. Scales with
  // the width (the bounding-box snap keeps large steps precise).
  int shrink_step_px = 1;
  // Which failing edges move. kAllWeakEdges (the thesis): on the synthetic
  // scenes it finds as many targets as kWeakestEdge, as tightly (detected
  // 0.954 vs 0.957, within 2 px 0.922 vs 0.917 at 160x120; 0.983 vs 0.979
  // and 0.974 both at 1280x960), in about half the time on cluttered
  // frames, whose zooms crawl (bench/cluster_bench.cc, busy:1).
  ShrinkRule shrink = ShrinkRule::kAllWeakEdges;
  // Overlapping windows (3.5: union). Provisional: kUnion is the thesis; the
  // end-to-end evaluation (sim + eval) decides between kUnion and
  // kKeepLargest (4.5.1); fusing by range (4.3.3) is FuseWindowsByRange,
  // after correspondence.
  OverlapMerge merge = OverlapMerge::kUnion;
  // Beyond the thesis: a second grid shifted by half a bin in x and y.
  // A target cut by a bin border splits its features between two (or four)
  // bins and may fall below the threshold in all of them; in the offset
  // grid it sits in the middle of a bin. On: small far targets (4-8 px) are
  // cut with probability ~(size / bin) per axis, and the extra bins cost
  // little; the duplicates it makes are merged away.
  bool offset_grid = true;
  // Record every zoom's succession of windows (Figure 4.3) in the result.
  // Off by default: on, it allocates per frame; for debugging and figures.
  bool keep_trace = false;

  // Empty when valid, else a message naming the bad field.
  std::string Check() const;
  // The defaults for an image `width_px` wide: bin_px, edge_band_px and
  // shrink_step_px scaled by width_px / 160 (rounded, >= 1; bin_px >= 2),
  // so that the zoom's geometry is the same on the same scene at any
  // resolution; densities and min_window_px unchanged (see above).
  static HistogramZoomOptions ForImageWidth(int width_px);
};

// The four edges of a window, in this order everywhere.
enum EdgeIndex { kEdgeTop = 0, kEdgeBottom = 1, kEdgeLeft = 2, kEdgeRight = 3 };

// Edge densities of a window (3.5). The band of an edge is the strip of
// min(band_px, window extent) pixels inside the window along that edge; the
// corner squares belong to two bands and count for both.
struct EdgeDensities {
  std::array<int, 4> near_edge{};   // features in each edge's band
  std::array<int, 4> length_px{};   // each edge's length (width or height)
  std::array<double, 4> density{};  // near_edge / length_px, features per px
  int perimeter_px = 0;             // sum of the lengths
  double collective = 0;            // sum(near_edge) / perimeter_px
  int weakest = kEdgeTop;           // index of the lowest density (ties: first)
  // Beyond the thesis: an edge is DETACHED when the strip of band_px just
  // inside its band is empty while the window extends beyond that strip:
  // its band's features are a stray cluster cut off from the object (a pair
  // of noise points, say), not the object's edge. (A triangle's apex is not
  // detached: its sides run through the strip.) Only when the window is
  // more than two bands deep across that edge.
  std::array<bool, 4> detached{};
};

template <class Counter>
void FindDetachedEdges(const Counter& counter, const cv::Rect& window, int band_px,
                       EdgeDensities& e);

// Counter: FeatureIntegral or ReferenceFeatureCounter (anything with
// int Count(const cv::Rect&) const). `window` non-empty, band_px >= 1.
// find_detached = false leaves `detached` all false (4 counts fewer).
template <class Counter>
EdgeDensities ComputeEdgeDensities(const Counter& counter, const cv::Rect& window, int band_px,
                                   bool find_detached = true) {
  EdgeDensities e;
  const int w = window.width, h = window.height;
  const int bx = std::min(band_px, w);
  const int by = std::min(band_px, h);
  const int x0 = window.x, y0 = window.y;
  const int x1 = window.x + w, y1 = window.y + h;
  e.near_edge[kEdgeTop] = counter.Count(cv::Rect(x0, y0, w, by));
  e.near_edge[kEdgeBottom] = counter.Count(cv::Rect(x0, y1 - by, w, by));
  e.near_edge[kEdgeLeft] = counter.Count(cv::Rect(x0, y0, bx, h));
  e.near_edge[kEdgeRight] = counter.Count(cv::Rect(x1 - bx, y0, bx, h));
  e.length_px = {w, w, h, h};
  int near_sum = 0;
  for (int k = 0; k < 4; ++k) {
    e.density[k] = static_cast<double>(e.near_edge[k]) / e.length_px[k];
    if (e.density[k] < e.density[e.weakest]) e.weakest = k;
    near_sum += e.near_edge[k];
    e.perimeter_px += e.length_px[k];
  }
  e.collective = static_cast<double>(near_sum) / e.perimeter_px;
  if (find_detached) FindDetachedEdges(counter, window, band_px, e);
  return e;
}

// Fills e.detached for `window` (see EdgeDensities::detached).
template <class Counter>
void FindDetachedEdges(const Counter& counter, const cv::Rect& window, int band_px,
                       EdgeDensities& e) {
  const int w = window.width, h = window.height;
  const int x0 = window.x, y0 = window.y;
  const int x1 = window.x + w, y1 = window.y + h;
  e.detached = {};
  if (h > 2 * band_px) {
    e.detached[kEdgeTop] = counter.Count(cv::Rect(x0, y0 + band_px, w, band_px)) == 0;
    e.detached[kEdgeBottom] = counter.Count(cv::Rect(x0, y1 - 2 * band_px, w, band_px)) == 0;
  }
  if (w > 2 * band_px) {
    e.detached[kEdgeLeft] = counter.Count(cv::Rect(x0 + band_px, y0, band_px, h)) == 0;
    e.detached[kEdgeRight] = counter.Count(cv::Rect(x1 - 2 * band_px, y0, band_px, h)) == 0;
  }
}

// How one selected bin's zoom ended.
enum class ZoomOutcome {
  kAccepted,  // the densities were met: an object window
  kTooSmall,  // shrank below min_window_px: a false detection (3.5)
  kEmpty,     // no feature in the window: rare - the start window is
              // centred on the mean of its bin's features, but those of a
              // spread-out bin may all lie over half a bin from their mean
};

const char* ZoomOutcomeName(ZoomOutcome outcome);  // "accepted", "too-small", "empty"

// One selected bin's zoom, as Figure 4.3 draws it.
struct ZoomTrace {
  int grid = 0;                   // 0 = thesis grid, 1 = offset grid
  cv::Point bin;                  // (column, row) in that grid
  int bin_features = 0;           // the bin's histogram count
  cv::Point2d mean_centre;        // mean geometric centre of its features, px
  std::vector<cv::Rect> windows;  // the bin-size start window, then the
                                  // window after each change; last = final
  ZoomOutcome outcome = ZoomOutcome::kAccepted;
};

struct HistogramZoomStats {
  int features = 0;             // feature points in the input
  cv::Size grid_bins;           // bins per row and column of the thesis grid
  int bins = 0;                 // bins examined, both grids
  int bin_threshold = 0;        // a bin needs MORE features than this
  int bins_over_threshold = 0;  // selected bins (zooms run)
  int accepted = 0;             // zooms that met the densities
  int rejected_too_small = 0;   // zooms rejected as false detections
  int rejected_empty = 0;       // zooms that ran out of features
  int iterations = 0;           // shrink iterations over all zooms
  MergeStats merge;             // duplicates removed, unions, drops
};

struct HistogramZoomResult {
  // Final object windows, right-image pixels, in row-major order of their
  // top-left corners; feature_count and edge_density measured on the final
  // rect.
  std::vector<ZoomWindow> windows;
  // Per selected bin, its succession of windows; only when
  // options.keep_trace (else empty).
  std::vector<ZoomTrace> trace;
  HistogramZoomStats stats;
};

// Buffers reused across frames: after the first frame at a resolution (and
// with as many candidate windows), HistogramZoom allocates nothing unless
// keep_trace is on. Not thread-safe: one workspace per thread.
struct HistogramZoomWorkspace {
  FeatureIntegral integral;                   // summed-area table of the feature mask
  std::vector<int> bin_of_x, bin_of_y;        // pixel -> bin column/row, per grid
                                              // (-1 outside the offset grid)
  std::vector<int> bin_count;                 // histogram, both grids
  std::vector<int64_t> bin_sum_x, bin_sum_y;  // for the mean centres
  std::vector<ZoomWindow> candidates;         // accepted zoom windows before merging
  cv::Size size_for_tables;                   // what bin_of_x/y were built for
  int bin_px_for_tables = 0;
};

// Histogram zooming on the right image's features. `features.points` (x =
// column, y = row) must lie in an image of `image_size` and be distinct
// (features.classes is not read). `result` is overwritten, its capacity
// reused. Throws std::invalid_argument on invalid options (the message
// names the field), an empty size, or a bad point.
void HistogramZoom(const FeatureSet& features, cv::Size image_size,
                   const HistogramZoomOptions& options, HistogramZoomWorkspace& workspace,
                   HistogramZoomResult& result);

// Convenience: a fresh workspace and result (allocates; not for the loop).
HistogramZoomResult HistogramZoom(const FeatureSet& features, cv::Size image_size,
                                  const HistogramZoomOptions& options);

// The same algorithm with every count and bounding box taken by looping over
// the points (ReferenceFeatureCounter): slow, the oracle for the tests.
HistogramZoomResult HistogramZoomReference(const FeatureSet& features, cv::Size image_size,
                                           const HistogramZoomOptions& options);

}  // namespace raven
