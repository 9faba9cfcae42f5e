// Colour window fitting: beyond the thesis, a step between histogram zooming
// (3.5) and feature group correspondence (3.6) that fits each zoom window to
// the object it lies on.
//
// Why: zoom windows are at most bin-sized (3.5), 6 px at 160x120, while the
// targets of the `raven` drive are 3-20 px. A window on a far sign holds the
// sign and the clutter around it, whose band (3.6) then matches the
// clutter's disparity; a window on a near sign holds a piece of it, whose
// size is then a piece's (the dimensional errors of 4.5.1). The thesis's own
// remedies (union, keep-largest, fusing by range) grow windows over
// neighbouring clutter as readily as over the rest of the object. Targets
// worth a driver's attention are conspicuous by colour (road signs are
// designed to be), so the object's extent is the connected region of the
// object's colour around the window:
//
//  1. Search region S: the window grown by margin_factor times its larger
//     side on every side (at least min_margin_px), clipped to the image.
//  2. Background colours: the mean colours of the eight half-sides of S's
//     border ring (the clutter around an object differs from side to side:
//     sky above, road below).
//  3. Seed: the pixel of the window whose colour is farthest (eq. 3-1) from
//     the nearest background colour: the window's most conspicuous colour
//     (windows over 15 px sampled on an 8x8-ish grid).
//     Below min_seed_contrast nothing stands out - or S's border lies on the
//     object itself (a piece of a large target): with grow_on_low_contrast
//     S is grown as in step 5 to tell which. At the largest S the window is
//     left as the zoom made it.
//  4. Region growing from the seed (4-connected, inside S), as a hybrid
//     fill (join_foreground: pixels unlike every background colour join
//     too) whose region is kept when it passes steps 5 and 6, else plain
//     (the plain fill is run first: when it reaches S's border, so does the
//     hybrid one, which then need not run; else the hybrid region is grown
//     from the plain one's rejected rim, not filled again). A hybrid
//     region reaching far past the plain one keeps the plain region's box
//     beside it (max_hybrid_extension). In the plain fill a pixel joins
//     when its colour is within tolerance of the reference colour (the mean
//     of the seed's 3x3 neighbours within tolerance of the seed, so that
//     sensor noise does not pick the reference and a small object's rim
//     does not pull it towards the background) - a fixed-range fill, which
//     does not creep along gradients as a neighbour-to-neighbour fill does.
//  5. The fitted window is the region's bounding box, when the region has at
//     least min_region_px pixels and does not reach S's border (an object
//     larger than S: S is grown by growth_factor, up to max_growths times,
//     and the fill repeated). Otherwise the window stays as the zoom made it.
//  5b. A hybrid region must be compact (min_fill_ratio of its box, holes
//     counted in), or the plain region is kept: a face with its figure is
//     compact, a foreground test leaking along the clutter is not.
//  6. Given the feature points (the zoom's FeatureIntegral), the fitted
//     window must pass the zoom's own acceptance test (3.5): collective edge
//     density and each edge's floor. A region that filled a stretch of road,
//     sky or lawn has no contrast features along some of its edges: the
//     window then stays as the zoom made it.
//  7. A window large enough to hold two colour regions (second_fit_min_px)
//     is fitted again from its most conspicuous colour unlike the first
//     fit's: both fits go on to correspondence.
//  8. A seed whose contrast is too low for the fill's tolerance (the fill
//     would run into the background) is filled once more with a tolerance
//     below its contrast (faint_tolerance_ratio), in the first S, and that
//     region's box goes on to correspondence beside the fit when it stays
//     near the window: a faint far sign. First and second fits alike.
// (Measured and left out: unioning fitted windows of one colour that touch,
// for a sign face cut into pieces by its own figure - on the `raven` drives
// it lowered the confidence of detection from 0.864 to 0.801, joining signs
// to clutter of their colour.)
//
// Pure function of the image and the window; allocation-free once the
// workspace has grown to the largest search region.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "raven/cluster/feature_integral.h"

namespace raven {

struct WindowFitOptions {
  // Search region margin per side, as a multiple of the window's larger
  // side. 1.5: a bin-sized piece of a target three bins wide reaches the
  // target's far edge from any piece.
  double margin_factor = 1.5;
  int min_margin_px = 2;
  // When the region reaches S's border (or, with grow_on_low_contrast, the
  // seed contrast is low), S's margin is multiplied by this and the fit
  // repeated, at most max_growths times.
  double growth_factor = 2.0;
  int max_growths = 1;
  // Off by default: on the `raven` drives (seeds 1-3) it left the
  // confidence of detection as it was at 1.3x the pipeline's time (the
  // targets there are at most a few bins wide).
  bool grow_on_low_contrast = false;
  // Largest colour distance (eq. 3-1, 8-bit units) from the reference colour
  // for a pixel to join. Sensor noise of 3 levels per channel gives
  // distances ~5-10, the weathering of a sign face ~10-20; the anti-aliased
  // rim of a sign is half way to the background. Measured on three `raven`
  // drives (seeds 1-3, 160x120, `raven eval`, mean confidence over
  // normalized distance 5-40; median width / height errors): without
  // fitting 0.821, 37 % / 32 %; tolerance 30: 0.867, 24 % / 33 %; 34:
  // 0.863, 23 % / 27 %; 38: 0.854, 22 % / 32 %; 45: 0.852, 20 % / 27 %, with
  // more phantoms (2.2 per frame against 1.8: regions spill into clutter of
  // a similar hue).
  double tolerance = 34.0;
  // Smallest seed contrast against the nearest background colour, 8-bit
  // units: below it the window is not on a conspicuous object. On the
  // drives above: confidence 0.855 with 40, 0.863 with 30 and with 22.
  double min_seed_contrast = 30.0;
  // Step 4's hybrid fill: first with every pixel unlike all the background
  // colours (farther than foreground_contrast from each) joining too, so
  // that a sign's figure (the walker, the letters, an arrow) does not cut
  // its face into pieces; the plain fill when that region fails step 5 or 6.
  // Measured on the `raven` drives (seeds 1-3, colour features; confidence,
  // median |w| / |h| errors, phantoms per frame): plain 0.931, 21 % / 24 %,
  // 2.7; hybrid with 30: 0.922, 11 % / 16 %, 3.3; 40: 0.936, 12 % / 18 %,
  // 3.0; 50: 0.933, 16 % / 22 %, 2.8. On the `hd` drive: 0.941 -> 0.930,
  // width / height errors 12 % / 17 % -> 6 % / 8 %.
  bool join_foreground = true;
  double foreground_contrast = 40.0;
  // The hybrid region is meant for a figure inside its face, but it can
  // also leak out of the face: a dark facade window touching a sign's corner
  // is unlike every ring colour when the ring misses it, and the box then
  // takes in the facade and is ranged at it. When the hybrid box reaches
  // past the plain region's box on some side by more than this fraction of
  // the plain box's size along that axis (at least one pixel), the plain
  // region's box is kept beside it (WindowFit::face_rect) and both are
  // corresponded: the stereo match, not the colours, tells a face's rim or
  // a vehicle's windows from what lies behind. First and second fits alike.
  // < 0: off. Measured (seeds 1-3 at 160x120 with each seed's calibrated
  // rig, confidence per target; and `raven demo --scenario hd`), off -> on:
  // hd yield 0.90 -> 1.00 (frames 5 and 14 were such leaks), the other hd
  // targets unchanged, x / y / z p95 2.57 / 1.24 / 2.36 -> 2.56 / 1.15 /
  // 2.40 %, hd phantoms 3.30 either way; 160x120 0.948 -> 0.956 (yield 0.86
  // -> 0.88, do-not-enter 0.98 -> 1.00, vehicle 0.99 -> 1.00), phantoms
  // 0.39 and |w| / |h| 11.0 / 14.7 % either way. For first fits only: hd
  // yield 0.97, 160x120 0.952. The same from 0.1 to 0.5 (a small reach
  // leaves the two boxes near-duplicates, and one is dropped); 1.0: hd
  // yield 0.94. Replacing the hybrid box by the plain one instead gave hd
  // yield 1.00 but x p95 3.35 % and height error 7.4 -> 13.9 % (an SUV's
  // roof and windows lie past its body colour), and 160x120 |w| / |h|
  // 17.0 / 20.2 %.
  double max_hybrid_extension = 0.25;
  // The faint fit (beyond step 4): a fixed-range fill separates an object
  // from its surroundings only when the tolerance is below the contrast
  // between them. A faint sign (a 4x4 px pink yield sign on a beige facade
  // at 40 m, 27-40 units from it) is within `tolerance` of its background:
  // its fill leaks into the facade, or the window fails, and the band of
  // the window that is left matches at the facade's disparity. When the
  // seed's contrast is below tolerance / faint_tolerance_ratio, the window
  // is filled once more, in the first search region, with the tolerance
  // faint_tolerance_ratio x the contrast, and that region's box (and its
  // face box, as above) is corresponded beside the fit when it passes steps
  // 5 and 6, lies within faint_reach_px of the window and is at least
  // faint_min_side_px on each side. A faint region reaching farther is a
  // slice of a gradient (the sky between tree crowns, seen at the trees'
  // disparity), not a faint object under the window. First and second fits
  // alike. 0: off. The faint region is filled only to one pixel past the
  // reach (a region getting there is not kept). Measured (seeds 1-3 at
  // 160x120 with each seed's calibrated rig; mean of the targets'
  // confidences, phantoms per frame, median |w| / |h|): off 0.956 (yield
  // 0.88, crosswalk 0.93), 0.39, 11.0 / 14.7 %; 0.6 0.970 (yield 0.95,
  // crosswalk 0.95; every target >= 0.91 on every seed), 0.43, 10.9 /
  // 14.8 %; 0.4-0.55 0.969-0.970, 0.41-0.43; 0.7 0.966, 0.41. The hd drive:
  // the same confidences and errors, phantoms 3.30 -> 3.32. Without the
  // reach bound 0.44 phantoms; as the only tolerance of every fit (no box
  // beside the fit) 0.50; as the second fits' only one, yield 0.93 but
  // crosswalk 0.92 (the second fits at `tolerance` that found it lost).
  // BM_Pipeline: 160x120 +7 %, hd +2 %. With the later defaults (low-
  // contrast windows dropped, the world limit over the road): off 0.955
  // (yield 0.88, crosswalk 0.92), 0.16 phantoms; 0.6 0.969, 0.17.
  double faint_tolerance_ratio = 0.6;
  int faint_reach_px = 3;
  int faint_min_side_px = 2;
  // Smallest region, pixels.
  int min_region_px = 4;
  // Step 5b: a hybrid region (join_foreground) whose box has at least
  // min_fill_box_px pixels must fill at least min_fill_ratio of it, its
  // holes counted in (the row-span hull: per row, from the region's first
  // pixel to its last), or the plain region is kept, as when the hybrid
  // one fails step 6. The hybrid fill is for a sign's figure inside its
  // face, and a face is compact (a triangle or a diamond fills half its
  // box, a disc 0.79); a hybrid region that is not has leaked along the
  // clutter, pixels unlike every ring colour joining far past the face (a
  // tree crown's dark shadows into the next crown), and its box, half on
  // the sky, was ranged at the trees. Measured (seeds 1-3 at 160x120 with
  // their calibrated rigs, pooled over normalized distance 5-40; held-out
  // seeds 4 and 5; the `hd` drive), off -> 0.45: phantoms a frame 0.150 ->
  // 0.133, seed 4 0.217 -> 0.200, seed 5 0.383 -> 0.367, hd 0.95 -> 0.87,
  // nominal rig 0.172 -> 0.161; every target's confidence and the hd x / y
  // / z errors unchanged; |w| / |h| 10.8 / 14.7 -> 10.6 / 14.8 %. 0.5:
  // 0.122, 0.200, 0.367, hd 0.83, |h| 15.0 % (a triangle with its
  // anti-aliased rim lost is near 0.5); 0.6: crosswalk 0.94 -> 0.93, seed
  // 5's 0.86 -> 0.83. The plain region tested too: 0.122 at 160x120 with
  // the window left as the zoom made it, but hd phantoms 1.00 and x p95
  // 2.6 -> 2.9 %; without the hull (the region's own pixels): seed 4's
  // yield 0.97 -> 0.94 (its plain region is the red border ring). 0: off.
  double min_fill_ratio = 0.45;
  int min_fill_box_px = 30;
  // Beyond step 3: a zoom window both of whose sides are at least this many
  // pixels may hold two conspicuous colour regions (a sign before a tree's
  // dark shadow, whose seed wins the window); it is fitted a second time
  // (FitSecondColourRegion) from its most conspicuous pixel whose colour is
  // farther than `tolerance` from the first fit's reference, in the first
  // search region only (no growth), and both fits are kept. 0: off.
  // Measured on the `raven` drives (seeds 1-3, 160x120, calibrated rig;
  // confidence averaged per target, median |w| / |h| errors, phantoms per
  // frame, pipeline time): off 0.934, 11.8 % / 15.8 %, 0.41, 1.24 ms; 4 px
  // 0.948 (crosswalk 0.86 -> 0.93), 10.9 % / 14.4 %, 0.43, 1.42 ms; 6 px
  // 0.943, 11.0 % / 15.1 %, 0.42. With growth as in step 5 (5 px): 0.949
  // but 0.51 phantoms. On the `hd` drive (4 px): crosswalk 0.79 -> 0.97,
  // merge-left 0.94 -> 0.97, x error p95 2.93 -> 2.57 %, 13.7 -> 16.1 ms.
  int second_fit_min_px = 4;
  // How step 4 fills: true, a row of S tested at once into a bit mask (16
  // pixels a step with AVX2) and the region grown on the masks; false, the
  // reference fill, pixel by pixel. The same regions (tested), the row-mask
  // fill in a fraction of the time.
  bool row_mask_fill = true;
  // Step 6 (with features): edge band and densities as in
  // HistogramZoomOptions (the pipeline copies the zoom's).
  int edge_band_px = 2;
  double min_edge_density = 0.5;
  double min_each_edge_density = 0.25;
  std::string Check() const;
};

enum class WindowFitStatus : uint8_t {
  kFitted,        // the window is the colour region's bounding box
  kLowContrast,   // no pixel of the window stands out from its surroundings
  kTooSmall,      // the region had fewer than min_region_px pixels
  kUnbounded,     // the region reached the search border at the largest S
  kNoEdgeSupport, // the region's box fails the zoom's edge-density test
};
const char* WindowFitStatusName(WindowFitStatus status);

struct WindowFit {
  cv::Rect rect;                 // the fitted window (the input when not kFitted)
  WindowFitStatus status = WindowFitStatus::kLowContrast;
  int region_px = 0;             // pixels in the colour region (kUnbounded: up to where the fill stopped)
  double seed_contrast = 0;      // the seed's distance to the nearest background colour
  cv::Vec3b reference{0, 0, 0};  // the fill's reference colour (BGR; when a seed was taken)
  // kFitted with the hybrid region, which reached past the plain one by
  // more than max_hybrid_extension: the plain region's box (which passed
  // steps 5 and 6 too), to be corresponded beside `rect`.
  bool face_alternative = false;
  cv::Rect face_rect;
  // The faint fit (faint_tolerance_ratio), whatever the status: its box,
  // and its face box when its hybrid region reached past its plain one, to
  // be corresponded beside `rect` (AppendAlternativeBoxes).
  bool faint_alternative = false;
  cv::Rect faint_rect;
  bool faint_face_alternative = false;
  cv::Rect faint_face_rect;
};

// The boxes a fit asks to be corresponded beside its `rect`: its face box,
// its faint box and the faint one's face box, each unless it repeats `rect`
// or an earlier one. Each is appended to `rects` with `window_index` to
// `of`. Allocation-free once the vectors have capacity.
void AppendAlternativeBoxes(const WindowFit& fit, int window_index, std::vector<cv::Rect>& rects,
                            std::vector<int>& of);

struct WindowFitWorkspace {
  // The row-mask fill (row_mask_fill): per row of S, 64-bit words of the
  // plain test's answers, of the hybrid test's, and of the region; per
  // word, which tests are done.
  std::vector<uint64_t> near_mask, hybrid_mask, joined;
  std::vector<uint8_t> word_state;
  // The reference fill: per pixel of S with a one-pixel frame, the fill that
  // last joined (stamp == join) or rejected (stamp == reject) it. A new fill
  // takes new stamps, so nothing is cleared between fills; the frame is
  // stamped rejected, so the fill needs no bounds tests.
  std::vector<uint32_t> stamp;
  uint32_t next_stamp = 1;
  std::vector<uint32_t> stack;  // fill stack: S-local (x, y), y in the high half
  std::vector<uint32_t> rejected;  // the plain fill's rejected pixels, packed as on the stack
  // Per row of S, the region's first and last column (step 5b).
  std::vector<int> span_first, span_last;
};

// image: CV_8UC3 (the right image the windows are on); window: inside the
// image, non-empty. features: the image's feature points (step 6), or null
// to skip the edge test. Throws std::invalid_argument otherwise.
WindowFit FitWindowToColourRegion(const cv::Mat& image, const cv::Rect& window,
                                  const WindowFitOptions& options, WindowFitWorkspace& workspace,
                                  const FeatureIntegral* features = nullptr);

// The window's second colour region (options.second_fit_min_px): the fit
// from the most conspicuous pixel whose colour is farther than
// options.tolerance from `first_reference` (the first fit's reference), in
// the first search region only; kLowContrast when no such pixel stands out.
WindowFit FitSecondColourRegion(const cv::Mat& image, const cv::Rect& window,
                                const cv::Vec3b& first_reference, const WindowFitOptions& options,
                                WindowFitWorkspace& workspace,
                                const FeatureIntegral* features = nullptr);

// All windows in place (rects replaced where fitted); `fits` gets one entry
// per window. Allocation-free once the vectors have capacity.
void FitWindowsToColourRegions(const cv::Mat& image, std::span<cv::Rect> windows,
                               const WindowFitOptions& options, std::vector<WindowFit>& fits,
                               WindowFitWorkspace& workspace,
                               const FeatureIntegral* features = nullptr);

// The second fits of the zoom windows `windows` (as the zoom made them)
// whose first fit `fits[i]` (FitWindowsToColourRegions) is kFitted and
// whose sides are both at least options.second_fit_min_px: each kFitted
// second fit's rect is appended to `second_windows` (cleared first) and its
// window's index to `second_of`, followed by its alternative boxes
// (AppendAlternativeBoxes; a second fit that is not kFitted may still have
// a faint box). Nothing when second_fit_min_px is 0.
// Allocation-free once the vectors have capacity.
void FitSecondColourRegions(const cv::Mat& image, std::span<const cv::Rect> windows,
                             std::span<const WindowFit> fits, const WindowFitOptions& options,
                             std::vector<cv::Rect>& second_windows, std::vector<int>& second_of,
                             WindowFitWorkspace& workspace,
                             const FeatureIntegral* features = nullptr);

}  // namespace raven
