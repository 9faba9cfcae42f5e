// Colour bands and colour cross optimisation (thesis 3.4, Figures 3.5-3.7).
//
// A colour band is a three-plane pixel vector representing an image or a
// sub-image: averaging across the columns of a strip gives a VERTICAL band
// (one colour per row, Figure 3.5); averaging across the rows of a window
// gives a HORIZONTAL band (one colour per column, Figure 3.6).
//
// Colour cross optimisation slides one band past the other and keeps the
// shift that minimises the total error: the mean colour distance (eq. 3-1)
// over the region of overlap (Figure 3.7). The same primitive serves the
// registration preprocessor (vertical bands, 3.4) and feature group
// correspondence (horizontal bands, 3.6).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace raven {

// A band stored as three planes (structure of arrays) so that the distance
// loops run over contiguous floats. Values are mean 8-bit intensities.
struct ColourBand {
  std::vector<float> b, g, r;
  int size() const { return static_cast<int>(b.size()); }
  void resize(int n) {
    b.resize(n);
    g.resize(n);
    r.resize(n);
  }
};

// Vertical colour band of a strip of a CV_8UC3 image: band[i] is the mean
// colour of row strip.y + i over the strip's columns. `band` is resized (its
// capacity reused). Throws std::invalid_argument when the image is not
// CV_8UC3 or the strip is empty or outside the image.
void VerticalColourBand(const cv::Mat& image, const cv::Rect& strip, ColourBand& band);

// The same with column weights: band[i] is the weighted mean colour of row
// strip.y + i, column strip.x + k weighing weights[k] (one per column of the
// strip, each at most 64, not all zero) - a taper across the strip
// (registration, 3.4). The sums are exact integers: the AVX2 path (byte
// multiply-adds, when the CPU has AVX2 and use_avx2) and the scalar loop
// give the same band bit for bit.
void WeightedVerticalColourBand(const cv::Mat& image, const cv::Rect& strip,
                                std::span<const uint8_t> weights, ColourBand& band,
                                bool use_avx2 = true);

// Horizontal colour band of a window: band[i] is the mean colour of column
// window.x + i over the window's rows.
void HorizontalColourBand(const cv::Mat& image, const cv::Rect& window, ColourBand& band);

// Registration applied the thesis's way (4.2): the image is never altered,
// coordinates are transformed when it is read. Mean colour of the rows
// [window.y, window.y + window.height) of the ALIGNED left image for each
// column of the window, each pixel read from `left` at
// left_from_aligned * (x, y) (raven/preprocess LeftFromAligned), bilinear,
// clamped to the border. Same layout as HorizontalColourBand.
void HorizontalColourBandMapped(const cv::Mat& left, const cv::Rect& window,
                                const cv::Matx23d& left_from_aligned, ColourBand& band);

// The bilinear colour of a CV_8UC3 image at (fx, fy), clamped to the image:
// the read HorizontalColourBandMapped makes, for other per-pixel reads
// through the registration's transform (match/patch_check.h).
inline void BilinearColourAt(const cv::Mat& image, float fx, float fy, float out[3]) {
  fx = std::clamp(fx, 0.0f, static_cast<float>(image.cols - 1));
  fy = std::clamp(fy, 0.0f, static_cast<float>(image.rows - 1));
  const int x0 = std::min(static_cast<int>(fx), std::max(0, image.cols - 2));
  const int y0 = std::min(static_cast<int>(fy), std::max(0, image.rows - 2));
  const float ax = fx - x0, ay = fy - y0;
  const uint8_t* p = image.ptr<uint8_t>(y0) + 3 * x0;
  const uint8_t* q = image.rows > 1 ? p + image.step[0] : p;
  const int dx = image.cols > 1 ? 3 : 0;
  const float w00 = (1 - ax) * (1 - ay), w01 = ax * (1 - ay), w10 = (1 - ax) * ay, w11 = ax * ay;
  for (int c = 0; c < 3; ++c) out[c] = w00 * p[c] + w01 * p[c + dx] + w10 * q[c] + w11 * q[c + dx];
}

// eq. 3-1: sqrt((r_a - r_b)^2 + (g_a - g_b)^2 + (b_a - b_b)^2).
inline float ColourDistance(const ColourBand& a, int i, const ColourBand& b, int j);

enum class SubpixelFit {
  kNone,         // whole-pixel shift, as the thesis
  kParabola,     // parabola through the minimum and its two neighbours
  kEquiangular,  // symmetric V through the three points: suits the L2 colour
                 // distance, whose error curve is V-shaped near the minimum
  kInterpolated, // minimise the error itself at fractional shifts, band b
                 // linearly interpolated, over [shift - 1, shift + 1]: no
                 // assumption on the curve's shape (between two whole shifts
                 // the error is convex, and its minimum is found by
                 // safeguarded Newton steps)
};

struct ColourCrossOptions {
  // Shifts tried: band b is read at i + shift for band a's index i.
  int min_shift = 0;  // samples
  int max_shift = 0;  // samples, inclusive
  // Shifts whose overlap is shorter than this are not considered: a tiny
  // overlap can match by chance. Samples; >= 1.
  int min_overlap = 1;
  SubpixelFit subpixel = SubpixelFit::kInterpolated;
  // Local minima closer than this to the best are the same valley and not a
  // rival for the uniqueness test. Samples.
  int rival_exclusion = 2;
  // Empty when valid, else names the bad field.
  std::string Check() const;
};

struct ColourCrossResult {
  bool valid = false;         // false when no shift had enough overlap
  int shift = 0;              // best whole-sample shift
  double shift_subpx = 0;     // refined shift (== shift for SubpixelFit::kNone)
  double error = 0;           // mean colour distance at the best shift (eq. 3-1 units)
  int overlap = 0;            // samples in the overlap at the best shift
  // Uniqueness: the lowest other local minimum outside the best valley, and
  // the ratio error / rival_error (1 = ambiguous, small = unique); rival_error
  // is +inf and ratio 0 when there is no rival.
  int rival_shift = 0;
  double rival_error = 0;
  double uniqueness_ratio = 0;
  // Sharpness of the minimum: mean rise of the error to the two neighbouring
  // shifts (0 when the minimum is at an end of the range).
  double sharpness = 0;
};

// Reusable scratch space so that a per-frame call allocates nothing once warm.
struct ColourCrossWorkspace {
  std::vector<double> errors;  // error per shift, index shift - min_shift
  std::vector<int> overlaps;
  // The interpolated subpixel search's per-sample terms (colour_band.cc,
  // MinimiseInterpolatedError), computed once per search.
  std::vector<double> subpixel_terms;
};

// Colour cross optimisation of band a against band b (Figure 3.7).
ColourCrossResult ColourCrossOptimize(const ColourBand& a, const ColourBand& b,
                                      const ColourCrossOptions& options,
                                      ColourCrossWorkspace& workspace);

// Mean colour distance at a fractional shift, band b linearly interpolated;
// NaN when the overlap is below min_overlap.
double ColourCrossErrorAt(const ColourBand& a, const ColourBand& b, double shift, int min_overlap);

// The error curve alone: mean colour distance for every shift in the range
// (NaN where the overlap is below min_overlap). The hot loop of both
// registration and correspondence: OpenCV universal intrinsics, four
// samples a step, bit for bit equal to the reference below.
void ColourCrossErrors(const ColourBand& a, const ColourBand& b, const ColourCrossOptions& options,
                       std::vector<double>& errors, std::vector<int>& overlaps);

// The plain loop that defines the result, summation order included: four
// float partial sums (sample j of the overlap into sum j mod 4), combined as
// (s0 + s1) + (s2 + s3).
void ColourCrossErrorsReference(const ColourBand& a, const ColourBand& b,
                                const ColourCrossOptions& options, std::vector<double>& errors,
                                std::vector<int>& overlaps);

inline float ColourDistance(const ColourBand& a, int i, const ColourBand& b, int j) {
  const float db = a.b[i] - b.b[j], dg = a.g[i] - b.g[j], dr = a.r[i] - b.r[j];
  return std::sqrt(db * db + dg * dg + dr * dr);
}

}  // namespace raven
