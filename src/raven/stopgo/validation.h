// Stop&Go data validation (thesis Appendix A.4, Figures A.7-A.10): removing
// the points that correspondence got wrong before they are clustered.
//
// 1. World limits (Figure A.10, "Reducing data by cropping to world
//    boundaries"): keep |x| <= max_abs_x_m, min_z_m <= z <= max_z_m and
//    y <= max_y_m. The x and z limits are applied first: they do not depend
//    on the ground, and a point at an absurd range would otherwise stretch
//    the height histogram over thousands of empty bins. The y limit is
//    applied with them (it is a ceiling; the histogram sets the floor).
// 2. Ground plane (Figure A.8): "A histogram of the data will show that the
//    first peak always corresponds to the ground plane. All data below this
//    plane is corrupted and must be removed." A wrong match below the
//    horizon almost always has too SMALL a disparity (A.3 pairs the nearest
//    candidate only when the true one is missing; Figure A.7), which puts
//    the point too far and therefore too low: below the road. The histogram
//    of heights y is scanned from the bottom; the first significant local
//    maximum is the ground. The ground height is refined to the median
//    height of the points in the peak bin and its two neighbours. A point
//    is below the ground when even its highest possible true height is:
//    its integer disparity d stands for a true one in [d - 1/2, d + 1/2],
//    and y is proportional to 1 / d, so the highest is y d / (d + 1/2) (y
//    negative). Such points, lower than the ground by more than
//    below_margin_m, are removed; a far road point rounded to a smaller
//    disparity is not. Optionally the road surface itself goes too
//    (ground_clearance_m): its features (lane markings, kerbs) are not
//    obstacles, and clustering by range (A.5) would
//    otherwise join them to whatever stands at the same range. No a priori
//    camera height is used (A.4: "In a system that does not use apriori
//    details about camera height, the ground plane is unknown").
// 3. Bin size (Figure A.9: "Undersized bins cause peaks to go unnoticed,
//    while oversized bins result in extraneous peaks"). Automatic by
//    default: the height resolution of the data, the median over the
//    points of the height change one pixel of disparity causes, |y| / d
//    (at a fixed pixel y is proportional to 1 / d). Integer disparities
//    scatter the road's points by about that much about the true height
//    (half a step either way at every range), so one bin of that width
//    holds the road at the typical range in one or two bins:
//    - narrower bins spread the road over many bins of a few points each,
//      none of them significant (the ground "goes unnoticed"), and the
//      errors below it stay;
//    - wider bins pool the road with the errors just below it, which then
//      form a peak of their own under the road (an "extraneous peak"), or
//      pool everything, so that the "ground" is the middle of the scene.
//    The tests show both on synthetic scenes (2 mm and 3 m bins) and the
//    automatic width avoiding them; results are the same for 0.5x to 2x
//    the resolution. The Freedman-Diaconis width 2 IQR n^(-1/3), the
//    textbook choice for a smooth density, is not used: the heights are a
//    spike (the road) on a spread of metres (everything standing on it),
//    the IQR is that spread, and FD's bins (0.5 m and more in the test
//    scenes) made the errors below the road the first peak in some of
//    them (a "ground" 0.8 m too low).

#pragma once

#include <string>
#include <vector>

#include "raven/stopgo/points.h"

namespace raven::stopgo {

struct ValidationOptions {
  // --- World limits (Figure A.10), thesis frame, metres ---
  // Lateral: the road and its verges out to beyond the roadside objects
  // (the simulator's signs stand 3.3-7.2 m off the rig's axis). 20 m.
  double max_abs_x_m = 20.0;
  // Nearest and farthest range kept. 1 m: closer than the rig's near range
  // (the pipeline searches down to min_range_m, 2 m). 100 m: beyond the
  // drives' objects of interest (the SUV starts 60 m ahead); there a 0.5 m
  // baseline gives 0.7 px of disparity at 160x120 and 2.9 px at 640x480,
  // and a point is about as likely a wrong match as a real one.
  double min_z_m = 1.0;
  double max_z_m = 100.0;
  // Ceiling: points higher than this above the rig are not obstacles on
  // the road (tree tops, building roofs, wrong matches in the sky). 6 m.
  double max_y_m = 6.0;

  // --- Ground plane (Figures A.8, A.9) ---
  bool remove_below_ground = true;
  // Height histogram bin, metres; 0 = automatic (see the header comment).
  double height_bin_m = 0.0;
  // Bounds of the automatic bin, metres: a floor for degenerate data (all
  // points at the height of the optical axis, |y| / d = 0) and a cap so
  // that the ground is never pooled with objects a metre above it.
  double min_auto_bin_m = 0.01;
  double max_auto_bin_m = 0.5;
  // A peak must hold at least this share of the histogrammed points and at
  // least min_peak_points of them: single wrong matches below the ground
  // (Figure A.7) are local maxima too. 2 % and 8 points.
  double min_peak_share = 0.02;
  int min_peak_points = 8;
  // Tolerance of the ground height, metres: a point is below the ground
  // when its highest possible true height (see above) is lower than the
  // refined ground by more than this. Default 0.05 m: the median of
  // hundreds of road points is far more precise; this allows for camber.
  double below_margin_m = 0.05;
  // Also remove points less than this above the ground (the road surface:
  // markings and kerbs), metres; 0 keeps them, as the thesis does.
  // Default 0.3 m, above the road's height scatter from integer
  // disparities (half a step: 0.08 m at 30 m at 640x480). Measured on the
  // ideal drive at 640x480: phantoms per frame 71 with 0, 0.1 with 0.3 m,
  // the targets' confidence unchanged (the road's features join no target
  // rectangle once the image-plane split is on, but become objects).
  double ground_clearance_m = 0.3;
  // Largest number of histogram bins (the bin widens when the data would
  // need more).
  int max_bins = 4096;

  std::string Check() const;
};

struct ValidationResult {
  int input = 0;
  int removed_world = 0;    // outside the world limits (Figure A.10)
  int removed_ground = 0;   // below the ground plane (A.4) or on it (ground_clearance_m)
  int kept = 0;
  bool ground_found = false;
  double bin_m = 0;         // histogram bin used
  double ground_y_m = 0;    // refined ground height (when found)
  double cut_y_m = 0;       // ground_y_m - below_margin_m: the plane below which points go
  int bins = 0;             // bins of the histogram
  int peak_bin = -1;        // the ground's bin, from the lowest
};

struct ValidationWorkspace {
  std::vector<float> values;  // scratch for quantiles
  std::vector<int> counts;    // histogram
};

// The automatic height bin of the points (header comment, item 3), metres,
// clamped to [options.min_auto_bin_m, options.max_auto_bin_m]. 0 points:
// max_auto_bin_m.
double AutomaticHeightBin(const std::vector<FeaturePoint>& points, const ValidationOptions& options,
                          ValidationWorkspace& workspace);

// The ground peak of a height histogram: the lowest bin that is a local
// maximum (>= the bin below, > the bin above; a plateau counts from its
// first bin) with at least min_count points; -1 when none.
int FirstSignificantPeak(const std::vector<int>& counts, int min_count);

// Filters points in place (order kept). Throws std::invalid_argument when
// options fail Check().
ValidationResult ValidatePoints(std::vector<FeaturePoint>& points, const ValidationOptions& options,
                                ValidationWorkspace& workspace);

}  // namespace raven::stopgo
