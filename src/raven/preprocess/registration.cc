#include "raven/preprocess/registration.h"

#include "raven/core/cpu_features.h"

#ifdef RAVEN_HAVE_AVX2_TARGET
#include <immintrin.h>
#endif

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

namespace raven {
namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;

double Clamp01(double v) { return std::clamp(v, 0.0, 1.0); }

// Ramp from 0 at `lo` to 1 at `hi` (lo < hi), or from 1 at lo to 0 at hi
// when lo > hi.
double Ramp(double v, double lo, double hi) { return Clamp01((v - lo) / (hi - lo)); }

// Standard deviation of a band along its samples, the three channels
// pooled: how much vertical structure the strip has to match on.
double BandTexture(const ColourBand& band) {
  const int n = band.size();
  if (n < 2) return 0.0;
  double mb = 0, mg = 0, mr = 0;
  for (int i = 0; i < n; ++i) {
    mb += band.b[i];
    mg += band.g[i];
    mr += band.r[i];
  }
  mb /= n;
  mg /= n;
  mr /= n;
  double v = 0;
  for (int i = 0; i < n; ++i) {
    const double db = band.b[i] - mb, dg = band.g[i] - mg, dr = band.r[i] - mr;
    v += db * db + dg * dg + dr * dr;
  }
  return std::sqrt(v / (3.0 * n));
}

// Linear interpolation of a band at a fractional index, clamped to its ends.
struct Sample {
  float b, g, r;
};
Sample BandAt(const ColourBand& band, double x) {
  const int n = band.size();
  if (x <= 0) return {band.b[0], band.g[0], band.r[0]};
  if (x >= n - 1) return {band.b[n - 1], band.g[n - 1], band.r[n - 1]};
  const int i = static_cast<int>(x);
  const float f = static_cast<float>(x - i);
  return {band.b[i] + f * (band.b[i + 1] - band.b[i]), band.g[i] + f * (band.g[i + 1] - band.g[i]),
          band.r[i] + f * (band.r[i + 1] - band.r[i])};
}

// Hann taper over a strip, t in [0, 1] across it: content that the
// horizontal disparity carries across a strip's side enters its band
// gradually instead of as a step (a slanted road edge near a side otherwise
// reads as a vertical shift).
double TaperAt(double t) {
  const double s = std::sin(std::numbers::pi * t);
  return s * s;
}

// The strip's band as the width-weighted mean of its sub-strip bands, each
// read at i + slope * (sub-strip centre - strip centre): with slope = 0 it
// is exactly the strip's vertical colour band; with the fitted roll's slope
// it is the band of the strip with the left image's slant removed.
void CombineSubBands(const ColourBand* sub, const int* sub_x0, int count, int x1, double centre,
                     double slope, bool taper, int rows, ColourBand& out) {
  out.resize(rows);
  std::fill(out.b.begin(), out.b.end(), 0.0f);
  std::fill(out.g.begin(), out.g.end(), 0.0f);
  std::fill(out.r.begin(), out.r.end(), 0.0f);
  const double span = x1 - sub_x0[0];
  double total = 0;
  for (int j = 0; j < count; ++j) {
    const int a = sub_x0[j], b = (j + 1 < count) ? sub_x0[j + 1] : x1;
    total += (b - a) * (taper ? TaperAt((0.5 * (a + b) - sub_x0[0]) / span) : 1.0);
  }
  for (int j = 0; j < count; ++j) {
    const int a = sub_x0[j], b = (j + 1 < count) ? sub_x0[j + 1] : x1;
    const float w = static_cast<float>(
        (b - a) * (taper ? TaperAt((0.5 * (a + b) - sub_x0[0]) / span) : 1.0) / total);
    const double offset = slope * (0.5 * (a + b - 1) - centre);
    if (offset == 0.0) {
      for (int i = 0; i < rows; ++i) {
        out.b[i] += w * sub[j].b[i];
        out.g[i] += w * sub[j].g[i];
        out.r[i] += w * sub[j].r[i];
      }
    } else {
      for (int i = 0; i < rows; ++i) {
        const Sample s = BandAt(sub[j], i + offset);
        out.b[i] += w * s.b;
        out.g[i] += w * s.g;
        out.r[i] += w * s.r;
      }
    }
  }
}

// CombineSubBands's weights (slope 0) per column of the strip, as
// WeightedVerticalColourBand takes them: each sub-strip's taper, the
// largest 64, none below 1 (all 64 without the taper). A column weighs
// taper_j / total in CombineSubBands, so the bands agree to the weights'
// rounding.
void StripColumnWeights(const int* sub_x0, int count, int x1, bool taper, std::vector<uint8_t>& out) {
  out.assign(static_cast<size_t>(x1 - sub_x0[0]), 64);
  if (!taper) return;
  const double span = x1 - sub_x0[0];
  double largest = 0;
  for (int j = 0; j < count; ++j) {
    const int a = sub_x0[j], b = (j + 1 < count) ? sub_x0[j + 1] : x1;
    largest = std::max(largest, TaperAt((0.5 * (a + b) - sub_x0[0]) / span));
  }
  for (int j = 0; j < count; ++j) {
    const int a = sub_x0[j], b = (j + 1 < count) ? sub_x0[j + 1] : x1;
    const double t = TaperAt((0.5 * (a + b) - sub_x0[0]) / span);
    const auto q = static_cast<uint8_t>(std::clamp<long>(std::lround(64.0 * t / largest), 1, 64));
    std::fill(out.begin() + (a - sub_x0[0]), out.begin() + (b - sub_x0[0]), q);
  }
}

// Keys cubic (a = -1/2) interpolation of one plane at a fractional index,
// clamped to the ends, and its derivative.
inline void CubicAt(const float* v, int n, double x, double& value, double& slope) {
  const int i = static_cast<int>(std::floor(x));
  const double t = x - i;
  auto at = [&](int k) { return static_cast<double>(v[std::clamp(k, 0, n - 1)]); };
  const double p0 = at(i - 1), p1 = at(i), p2 = at(i + 1), p3 = at(i + 2);
  const double c1 = 0.5 * (p2 - p0), c2 = p0 - 2.5 * p1 + 2 * p2 - 0.5 * p3,
               c3 = 0.5 * (p3 - p0) + 1.5 * (p1 - p2);
  value = p1 + t * (c1 + t * (c2 + t * c3));
  slope = c1 + t * (2 * c2 + 3 * t * c3);
}

// Subpixel refinement of the shift of band b against band a by Gauss-Newton
// on the sum of squared colour differences (eq. 3-1 squared), b read with
// cubic interpolation. Linear interpolation of one band (the
// golden-section fit) smooths it at fractional shifts only, which pulls the
// minimum towards whole samples ("pixel locking", ~0.08 px here); a
// cubic-interpolated least-squares step does not. Returns the start when
// the step does not settle within +-1 sample of it.
double RefineShiftLeastSquares(const ColourBand& a, const ColourBand& b, double start) {
  const int na = a.size(), nb = b.size();
  double s = start;
  for (int iter = 0; iter < 8; ++iter) {
    const int lo = std::max(1, static_cast<int>(std::ceil(-s)) + 1);
    const int hi = std::min(na - 1, static_cast<int>(std::floor(nb - 2 - s)));
    double jtj = 0, jtr = 0;
    for (int i = lo; i < hi; ++i) {
      double vb, gb, vg, gg, vr, gr;
      CubicAt(b.b.data(), nb, i + s, vb, gb);
      CubicAt(b.g.data(), nb, i + s, vg, gg);
      CubicAt(b.r.data(), nb, i + s, vr, gr);
      jtj += gb * gb + gg * gg + gr * gr;
      jtr += gb * (a.b[i] - vb) + gg * (a.g[i] - vg) + gr * (a.r[i] - vr);
    }
    if (!(jtj > 0)) return start;
    const double step = std::clamp(jtr / jtj, -0.5, 0.5);
    s += step;
    if (std::abs(s - start) > 1.0) return start;
    if (std::abs(step) < 1e-4) break;
  }
  return s;
}

// Least-squares line shift = intercept + slope * (column - centre) through
// the used strips (closed form; for the thesis's three equally spaced
// strips it is intercept = mean, slope = (d2 - d0) / (c2 - c0)).
struct LineFit {
  double intercept = 0, slope = 0, residual = 0;
  int used = 0;
};
LineFit FitLine(const std::vector<StripShift>& strips, double centre) {
  LineFit fit;
  double sx = 0, sd = 0;
  for (const auto& s : strips)
    if (s.used) {
      sx += s.centre_column - centre;
      sd += s.shift_px;
      ++fit.used;
    }
  if (fit.used < 2) return fit;
  const double mx = sx / fit.used, md = sd / fit.used;
  double sxx = 0, sxd = 0;
  for (const auto& s : strips)
    if (s.used) {
      const double x = s.centre_column - centre - mx;
      sxx += x * x;
      sxd += x * (s.shift_px - md);
    }
  fit.slope = sxx > 0 ? sxd / sxx : 0.0;
  fit.intercept = md - fit.slope * mx;
  if (fit.used > 2) {
    double ss = 0;
    for (const auto& s : strips)
      if (s.used) {
        const double r = s.shift_px - (fit.intercept + fit.slope * (s.centre_column - centre));
        ss += r * r;
      }
    fit.residual = std::sqrt(ss / (fit.used - 2));
  }
  return fit;
}

void CheckPair(const cv::Mat& left, const cv::Mat& right) {
  if (left.type() != CV_8UC3 || right.type() != CV_8UC3)
    throw std::invalid_argument("EstimateRegistration: images must be 8-bit colour (CV_8UC3)");
  if (left.size() != right.size())
    throw std::invalid_argument("EstimateRegistration: left image is " +
                                std::to_string(left.cols) + "x" + std::to_string(left.rows) +
                                ", right " + std::to_string(right.cols) + "x" +
                                std::to_string(right.rows));
  if (left.cols < 8 || left.rows < 8)
    throw std::invalid_argument("EstimateRegistration: images must be at least 8x8");
}

// Resets an estimate, keeping its strips' capacity (no allocation per
// frame in the Registrar); the strips are left empty.
void FreshEstimate(RegistrationEstimate& est) {
  std::vector<StripShift> strips_buffer = std::move(est.strips);
  est = RegistrationEstimate{};
  est.strips = std::move(strips_buffer);
  est.strips.clear();
}

// The points' agreement with one shift and roll: enough of them, most of
// them on one line, and little scatter about it.
double PointAgreement(const RegistrationOptions& options, const PointRefinementResult& r) {
  const double min_points = options.points.min_points;
  return Ramp(r.inliers, min_points, 3 * min_points) *
         Ramp(static_cast<double>(r.inliers) / std::max(1, r.points), 0.5, 0.8) *
         std::exp(-std::pow(r.residual_px / options.point_scatter_px, 2));
}

// The point refinement's rounds from est's shift and roll (the points
// prepared), replacing them when a round's fit is valid; then the far
// background's disparity when asked for.
void RefineByPoints(const RegistrationOptions& options, const PointRefinementOptions& points,
                    RegistrationWorkspace& ws, RegistrationEstimate& est) {
  for (int round = 0; round < options.point_rounds; ++round) {
    const PointRefinementResult r =
        RefineRegistrationByPoints(est.shift_px, est.roll_deg, points, ws.points);
    if (!r.valid) break;
    est.point_fit = r;
    est.refined = true;
    est.shift_px = r.shift_px;
    est.roll_deg = r.roll_deg;
    est.residual_px = r.residual_px;
  }
  if (!est.refined || !options.estimate_infinity_disparity) return;
  std::vector<double>& d = ws.disparities;
  d.clear();
  for (const RegistrationPoint& p : ws.points.points)
    if (p.inlier) d.push_back(p.left.x - p.right.x);
  if (static_cast<int>(d.size()) >= options.points.min_points) {
    const size_t k = std::min(d.size() - 1, static_cast<size_t>(options.infinity_quantile * d.size()));
    std::nth_element(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(k), d.end());
    est.infinity_disparity_px = d[k];
    est.infinity_valid = true;
  }
}

}  // namespace

std::string RegistrationOptions::Check() const {
  if (strips < 2) return "strips: must be >= 2 (a line needs two points)";
  if (sub_strips < 1) return "sub_strips: must be >= 1";
  if (!(search_fraction > 0 && search_fraction <= 0.5))
    return "search_fraction: must be in (0, 0.5]";
  if (refine_passes < 0) return "refine_passes: must be >= 0";
  if (refine_radius_px < 1) return "refine_radius_px: must be >= 1";
  if (!(texture_min_levels >= 0 && texture_good_levels > texture_min_levels))
    return "texture_good_levels: must exceed texture_min_levels >= 0";
  if (!(valley_good_depth > 0 && valley_good_depth <= 1)) return "valley_good_depth: must be in (0, 1]";
  if (!(uniqueness_good >= 0 && uniqueness_max > uniqueness_good && uniqueness_max <= 1))
    return "uniqueness_max: must be in (uniqueness_good, 1], uniqueness_good >= 0";
  if (!(agreement_scale_px > 0)) return "agreement_scale_px: must be > 0";
  if (!(min_strip_confidence >= 0 && min_strip_confidence < 1))
    return "min_strip_confidence: must be in [0, 1)";
  if (const std::string e = points.Check(); !e.empty()) return "points." + e;
  if (point_rounds < 1) return "point_rounds: must be >= 1";
  if (!(point_scatter_px > 0)) return "point_scatter_px: must be > 0";
  if (!(infinity_quantile >= 0 && infinity_quantile < 1)) return "infinity_quantile: must be in [0, 1)";
  if (tracking_search_px < 0 || tracking_search_px > 8) return "tracking_search_px: must be in [0, 8]";
  return {};
}

void EstimateRegistration(const cv::Mat& left, const cv::Mat& right,
                          const RegistrationOptions& options, RegistrationWorkspace& ws,
                          RegistrationEstimate& est) {
  CheckPair(left, right);
  if (const std::string e = options.Check(); !e.empty())
    throw std::invalid_argument("RegistrationOptions." + e);
  const int width = left.cols, rows = left.rows;
  const int strips = std::min(options.strips, width);
  const double centre = 0.5 * (width - 1);
  const int max_shift = std::max(1, static_cast<int>(std::lround(options.search_fraction * rows)));

  // Sub-strip layout: strip k is columns [k W / n, (k+1) W / n) (thesis:
  // three equal vertical strips), cut again into equal sub-strips.
  int sub = options.sub_strips;
  for (int k = 0; k < strips; ++k)
    sub = std::min(sub, (k + 1) * width / strips - k * width / strips);
  sub = std::max(sub, 1);
  // With no refinement passes the strips' bands are all that is needed:
  // each read in one pass with its sub-strips' taper as column weights
  // (WeightedVerticalColourBand). The passes re-read the left sub-strip
  // bands along the roll, so then those are kept.
  const bool direct = options.refine_passes == 0;
  const size_t sub_count = direct ? 0 : static_cast<size_t>(strips) * sub;
  ws.left_sub.resize(sub_count);
  ws.right_sub.resize(sub_count);
  ws.strips.resize(strips);
  std::vector<int>& x0s = ws.sub_x0;
  x0s.resize(static_cast<size_t>(strips) * sub);
  for (int k = 0; k < strips; ++k) {
    StripShift& s = ws.strips[k];
    s = StripShift{};
    s.x0 = k * width / strips;
    s.x1 = (k + 1) * width / strips;
    s.centre_column = 0.5 * (s.x0 + s.x1 - 1);
    for (int j = 0; j < sub; ++j) {
      const int a = s.x0 + j * (s.x1 - s.x0) / sub, b = s.x0 + (j + 1) * (s.x1 - s.x0) / sub;
      const size_t idx = static_cast<size_t>(k) * sub + j;
      x0s[idx] = a;
      if (direct) continue;
      VerticalColourBand(left, cv::Rect(a, 0, b - a, rows), ws.left_sub[idx]);
      VerticalColourBand(right, cv::Rect(a, 0, b - a, rows), ws.right_sub[idx]);
    }
  }
  // The strip's band, unrolled (slope 0): the sub-strips' weighted mean.
  const auto strip_bands = [&](int k) {
    const StripShift& s = ws.strips[k];
    const size_t base = static_cast<size_t>(k) * sub;
    if (!direct) {
      CombineSubBands(&ws.right_sub[base], &x0s[base], sub, s.x1, s.centre_column, 0.0, options.taper,
                      rows, ws.right_band);
      CombineSubBands(&ws.left_sub[base], &x0s[base], sub, s.x1, s.centre_column, 0.0, options.taper,
                      rows, ws.left_band);
      return;
    }
    StripColumnWeights(&x0s[base], sub, s.x1, options.taper, ws.column_weights);
    const cv::Rect strip(s.x0, 0, s.x1 - s.x0, rows);
    WeightedVerticalColourBand(right, strip, ws.column_weights, ws.right_band);
    WeightedVerticalColourBand(left, strip, ws.column_weights, ws.left_band);
  };

  ColourCrossOptions cross;
  cross.min_shift = -max_shift;
  cross.max_shift = max_shift;
  cross.min_overlap = std::max(1, rows / 2);
  cross.subpixel = options.subpixel;

  // Pass 1: the thesis's matching of whole strips (no de-rolling).
  for (int k = 0; k < strips; ++k) {
    StripShift& s = ws.strips[k];
    strip_bands(k);
    const ColourCrossResult r = ColourCrossOptimize(ws.right_band, ws.left_band, cross, ws.cross);
    s.texture_levels = BandTexture(ws.right_band);
    if (!r.valid) continue;
    s.shift_px = options.least_squares_subpixel
                     ? RefineShiftLeastSquares(ws.right_band, ws.left_band, r.shift_subpx)
                     : r.shift_subpx;
    s.error = r.error;
    s.uniqueness_ratio = r.uniqueness_ratio;
    ws.sorted.clear();
    for (double e : ws.cross.errors)
      if (std::isfinite(e)) ws.sorted.push_back(e);
    double median = r.error;
    if (!ws.sorted.empty()) {
      auto mid = ws.sorted.begin() + static_cast<std::ptrdiff_t>(ws.sorted.size() / 2);
      std::nth_element(ws.sorted.begin(), mid, ws.sorted.end());
      median = *mid;
    }
    s.valley_depth = median > 0 ? (median - r.error) / median : 0.0;
    // A minimum at the end of the search range may have a better one
    // beyond it: not an estimate.
    const bool at_end = r.shift <= cross.min_shift || r.shift >= cross.max_shift;
    s.confidence =
        at_end ? 0.0
               : Ramp(s.texture_levels, options.texture_min_levels, options.texture_good_levels) *
                     Ramp(s.valley_depth, 0.0, options.valley_good_depth) *
                     Ramp(s.uniqueness_ratio, options.uniqueness_max, options.uniqueness_good);
    s.used = s.confidence >= options.min_strip_confidence && s.confidence > 0;
  }
  LineFit fit = FitLine(ws.strips, centre);

  // Refinement: re-read the left sub-bands along the fitted slope (the
  // roll's slant inside each strip blurs its band) and match each strip
  // again near its shift.
  for (int pass = 0; pass < options.refine_passes && fit.used >= 2 && sub > 1; ++pass) {
    for (int k = 0; k < strips; ++k) {
      StripShift& s = ws.strips[k];
      if (!s.used) continue;
      const size_t base = static_cast<size_t>(k) * sub;
      CombineSubBands(&ws.right_sub[base], &x0s[base], sub, s.x1, s.centre_column, 0.0, options.taper, rows,
                      ws.right_band);
      CombineSubBands(&ws.left_sub[base], &x0s[base], sub, s.x1, s.centre_column, fit.slope, options.taper, rows,
                      ws.left_band);
      ColourCrossOptions near = cross;
      const int whole = static_cast<int>(std::lround(s.shift_px));
      near.min_shift = std::max(cross.min_shift, whole - options.refine_radius_px);
      near.max_shift = std::min(cross.max_shift, whole + options.refine_radius_px);
      const ColourCrossResult r = ColourCrossOptimize(ws.right_band, ws.left_band, near, ws.cross);
      if (!r.valid) continue;
      s.shift_px = options.least_squares_subpixel
                       ? RefineShiftLeastSquares(ws.right_band, ws.left_band, r.shift_subpx)
                       : r.shift_subpx;
      s.error = r.error;
    }
    fit = FitLine(ws.strips, centre);
  }

  FreshEstimate(est);
  est.strips.assign(ws.strips.begin(), ws.strips.end());
  est.strips_used = fit.used;
  if (fit.used < 2) return;  // no usable estimate: confidence 0
  // How much structure the pair has to register on: the weakest strip
  // that entered the fit (texture, depth and uniqueness of its minimum).
  double weakest = 1.0;
  for (const auto& s : ws.strips)
    if (s.used) weakest = std::min(weakest, s.confidence);
  est.residual_px = fit.residual;
  est.shift_px = fit.intercept;
  est.roll_deg = std::atan(fit.slope) / kDegToRad;
  // How well the measurements agree with one shift and roll: the strips'
  // residual about their line (three strips; two give an exact line and
  // nothing to check it with)...
  double agreement = std::exp(-std::pow(fit.residual / options.agreement_scale_px, 2)) *
                     (fit.used == 2 ? 0.5 : 1.0);
  if (options.point_refinement && weakest > 0) {
    // ... or, once refined, the points' (PointAgreement). When the
    // refinement failed the bands' answer stands, at half the confidence
    // (it is good to about 0.3 px and 0.4 degrees, not to the refinement's
    // precision).
    PrepareRegistrationPoints(left, right, est.roll_deg, options.points, ws.points);
    RefineByPoints(options, options.points, ws, est);
    agreement = est.refined ? PointAgreement(options, est.point_fit) : 0.5 * agreement;
  }
  est.confidence = weakest * agreement;
  if (!(est.confidence > 0)) {
    // No usable estimate (CONTRACT: confidence 0): report no correction.
    est.confidence = 0;
    est.shift_px = 0;
    est.roll_deg = 0;
  }
}

RegistrationEstimate EstimateRegistration(const cv::Mat& left, const cv::Mat& right,
                                          const RegistrationOptions& options,
                                          RegistrationWorkspace& ws) {
  RegistrationEstimate est;
  EstimateRegistration(left, right, options, ws, est);
  return est;
}

RegistrationEstimate EstimateRegistration(const cv::Mat& left, const cv::Mat& right,
                                          const RegistrationOptions& options) {
  RegistrationWorkspace ws;
  return EstimateRegistration(left, right, options, ws);
}

void TrackRegistration(const cv::Mat& left, const cv::Mat& right, double shift_px,
                       double roll_deg, const RegistrationOptions& options,
                       RegistrationWorkspace& ws, RegistrationEstimate& est) {
  CheckPair(left, right);
  if (const std::string e = options.Check(); !e.empty())
    throw std::invalid_argument("RegistrationOptions." + e);
  FreshEstimate(est);
  est.tracked = true;
  est.shift_px = shift_px;
  est.roll_deg = roll_deg;
  PointRefinementOptions points = options.points;
  points.vertical_search_px = options.tracking_search_px;
  PrepareRegistrationPoints(left, right, roll_deg, points, ws.points);
  RefineByPoints(options, points, ws, est);
  est.confidence = est.refined ? PointAgreement(options, est.point_fit) : 0.0;
  if (!(est.confidence > 0)) {
    est.confidence = 0;
    est.shift_px = 0;
    est.roll_deg = 0;
  }
}

cv::Matx23d LeftFromAligned(double shift_px, double roll_deg, cv::Size size,
                            double disparity_offset_px) {
  const double cx = 0.5 * (size.width - 1), cy = 0.5 * (size.height - 1);
  const double c = std::cos(roll_deg * kDegToRad), s = std::sin(roll_deg * kDegToRad);
  // (x', y') = centre + R(roll) ((x, y) - centre) + (0, shift): a positive
  // roll makes the matching left row grow with the column (CONTRACT).
  return cv::Matx23d(c, -s, cx - c * cx + s * cy + disparity_offset_px,  //
                     s, c, cy - s * cx - c * cy + shift_px);
}

namespace {

#ifdef RAVEN_HAVE_AVX2_TARGET
// WarpLeftToAligned's inside pixels of a CV_8UC3 row, 8 at a time, from the
// pixel at source position (fx, fy) (16.16) over at most `count` pixels:
// the four taps of each pixel gathered as 32-bit words (its three bytes and
// the next pixel's first), the same 1/256-pixel weights and rounding as the
// scalar loop, so the output is the same to the bit. Returns the pixels it
// did (it stops at a group with a tap, or the fourth byte of a tap's word,
// outside the image, or where a 16-byte store would pass `count`).
RAVEN_TARGET_AVX2 int WarpRowBgrAvx2(const cv::Mat& left, int w, int h, int64_t fx, int64_t fy,
                                     int64_t dx_x, int64_t dy_x, uint8_t* out, int count) {
  // Column offsets stay in 32 bits: the source is at most 2^31 bytes.
  if (static_cast<double>(left.step[0]) * h >= 2147483647.0 || w >= 32768) return 0;
  const __m256i lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  const __m256i step_x = _mm256_set1_epi32(static_cast<int>(dx_x)), step_y = _mm256_set1_epi32(static_cast<int>(dy_x));
  const __m256i byte = _mm256_set1_epi32(255), k256 = _mm256_set1_epi32(256), half = _mm256_set1_epi32(32768);
  const __m256i step = _mm256_set1_epi32(static_cast<int>(left.step[0]));
  const __m256i three = _mm256_set1_epi32(3);
  // Drops each pixel's fourth byte: 4 pixels of 4 bytes -> 12 bytes per 128-bit lane.
  const __m256i pack = _mm256_setr_epi8(0, 1, 2, 4, 5, 6, 8, 9, 10, 12, 13, 14, -1, -1, -1, -1,  //
                                        0, 1, 2, 4, 5, 6, 8, 9, 10, 12, 13, 14, -1, -1, -1, -1);
  const int* base = reinterpret_cast<const int*>(left.data);
  int x = 0;
  for (; x + 9 <= count; x += 8) {
    const int64_t gx = fx + x * dx_x, gy = fy + x * dy_x;
    // 16.16 positions of the group fit in 32 bits (|position| < 32768 px).
    if (gx < 0 || gy < 0 || gx + 8 * dx_x >= (static_cast<int64_t>(w) << 16) ||
        gy + 8 * dy_x >= (static_cast<int64_t>(h) << 16) || gy + 8 * dy_x < 0 || gx + 8 * dx_x < 0)
      break;
    const __m256i px = _mm256_add_epi32(_mm256_set1_epi32(static_cast<int>(gx)), _mm256_mullo_epi32(lane, step_x));
    const __m256i py = _mm256_add_epi32(_mm256_set1_epi32(static_cast<int>(gy)), _mm256_mullo_epi32(lane, step_y));
    const __m256i ix = _mm256_srai_epi32(px, 16), iy = _mm256_srai_epi32(py, 16);
    // Every tap inside, and the word read for the right taps too: ix + 2 < w
    // and iy + 1 < h for all lanes.
    const __m256i bad = _mm256_or_si256(_mm256_cmpgt_epi32(_mm256_add_epi32(ix, _mm256_set1_epi32(3)), _mm256_set1_epi32(w)),
                                        _mm256_cmpgt_epi32(_mm256_add_epi32(iy, _mm256_set1_epi32(2)), _mm256_set1_epi32(h)));
    if (!_mm256_testz_si256(bad, bad)) break;
    const __m256i ax = _mm256_and_si256(_mm256_srai_epi32(px, 8), byte);
    const __m256i ay = _mm256_and_si256(_mm256_srai_epi32(py, 8), byte);
    const __m256i bx = _mm256_sub_epi32(k256, ax), by = _mm256_sub_epi32(k256, ay);
    const __m256i w00 = _mm256_mullo_epi32(bx, by), w01 = _mm256_mullo_epi32(ax, by);
    const __m256i w10 = _mm256_mullo_epi32(bx, ay), w11 = _mm256_mullo_epi32(ax, ay);
    __m256i t00, t01, t10, t11;
    const int ix0 = _mm256_extract_epi32(ix, 0), iy0 = _mm256_extract_epi32(iy, 0);
    const __m256i run = _mm256_add_epi32(_mm256_set1_epi32(ix0), lane);
    const __m256i same = _mm256_and_si256(_mm256_cmpeq_epi32(ix, run),
                                          _mm256_cmpeq_epi32(iy, _mm256_set1_epi32(iy0)));
    if (_mm256_movemask_epi8(same) == -1) {
      // The usual case for a small roll: the group reads 9 consecutive
      // pixels of two rows. Each 128-bit lane loads 16 bytes (4 pixels and
      // the next) and shuffles them into the pixels' words.
      const uint8_t* p0 = left.ptr<uint8_t>(iy0) + 3 * static_cast<size_t>(ix0);
      const uint8_t* p1 = p0 + left.step[0];
      const __m256i r0 = _mm256_loadu2_m128i(reinterpret_cast<const __m128i*>(p0 + 12),
                                             reinterpret_cast<const __m128i*>(p0));
      const __m256i r1 = _mm256_loadu2_m128i(reinterpret_cast<const __m128i*>(p1 + 12),
                                             reinterpret_cast<const __m128i*>(p1));
      const __m256i left_tap = _mm256_setr_epi8(0, 1, 2, 3, 3, 4, 5, 6, 6, 7, 8, 9, 9, 10, 11, 12,  //
                                                0, 1, 2, 3, 3, 4, 5, 6, 6, 7, 8, 9, 9, 10, 11, 12);
      const __m256i right_tap = _mm256_setr_epi8(3, 4, 5, 6, 6, 7, 8, 9, 9, 10, 11, 12, 12, 13, 14, 15,  //
                                                 3, 4, 5, 6, 6, 7, 8, 9, 9, 10, 11, 12, 12, 13, 14, 15);
      t00 = _mm256_shuffle_epi8(r0, left_tap);
      t01 = _mm256_shuffle_epi8(r0, right_tap);
      t10 = _mm256_shuffle_epi8(r1, left_tap);
      t11 = _mm256_shuffle_epi8(r1, right_tap);
    } else {
      const __m256i off = _mm256_add_epi32(_mm256_mullo_epi32(iy, step), _mm256_mullo_epi32(ix, three));
      const __m256i off1 = _mm256_add_epi32(off, three);
      t00 = _mm256_i32gather_epi32(base, off, 1);
      t01 = _mm256_i32gather_epi32(base, off1, 1);
      t10 = _mm256_i32gather_epi32(base, _mm256_add_epi32(off, step), 1);
      t11 = _mm256_i32gather_epi32(base, _mm256_add_epi32(off1, step), 1);
    }
    __m256i result = _mm256_setzero_si256();
    for (int c = 0; c < 3; ++c) {
      // The channel's byte of each tap's word (a lambda would not inherit
      // the target attribute).
      const __m128i shift = _mm_cvtsi32_si128(8 * c);
      const __m256i c00 = _mm256_and_si256(_mm256_srl_epi32(t00, shift), byte);
      const __m256i c01 = _mm256_and_si256(_mm256_srl_epi32(t01, shift), byte);
      const __m256i c10 = _mm256_and_si256(_mm256_srl_epi32(t10, shift), byte);
      const __m256i c11 = _mm256_and_si256(_mm256_srl_epi32(t11, shift), byte);
      __m256i v = _mm256_mullo_epi32(c00, w00);
      v = _mm256_add_epi32(v, _mm256_mullo_epi32(c01, w01));
      v = _mm256_add_epi32(v, _mm256_mullo_epi32(c10, w10));
      v = _mm256_add_epi32(v, _mm256_mullo_epi32(c11, w11));
      v = _mm256_srli_epi32(_mm256_add_epi32(v, half), 16);
      result = _mm256_or_si256(result, _mm256_sll_epi32(v, shift));
    }
    const __m256i packed = _mm256_shuffle_epi8(result, pack);
    uint8_t* o = out + 3 * x;
    _mm_storeu_si128(reinterpret_cast<__m128i*>(o), _mm256_castsi256_si128(packed));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(o + 12), _mm256_extracti128_si256(packed, 1));
  }
  return x;
}
#endif

}  // namespace

void WarpLeftToAligned(const cv::Mat& left, const cv::Matx23d& left_from_aligned,
                       cv::Mat& aligned, bool use_avx2) {
  if (left.empty()) throw std::invalid_argument("WarpLeftToAligned: empty image");
  if (left.depth() != CV_8U || left.channels() > 4)
    throw std::invalid_argument("WarpLeftToAligned: image must be 8-bit with 1 to 4 channels");
  if (aligned.data == left.data) throw std::invalid_argument("WarpLeftToAligned: in-place warp");
  // By hand rather than cv::warpAffine, which allocates its tile buffers on
  // every call (the pipeline allocates nothing per frame once warm): the
  // affine map of cv::WARP_INVERSE_MAP, bilinear with 1/256-pixel weights,
  // each tap clamped to the image (cv::BORDER_REPLICATE).
  aligned.create(left.size(), left.type());
  const int w = left.cols, h = left.rows, cn = left.channels();
  const bool avx2 = use_avx2 && CpuHasAvx2Fma();
  (void)avx2;
  const cv::Matx23d& m = left_from_aligned;
  // Source coordinates in 16.16 fixed point, stepped along the row: over
  // 8192 columns the rounding of the step adds < 0.07 px.
  constexpr double kOne = 65536.0;
  const int64_t dx_x = std::llround(m(0, 0) * kOne), dy_x = std::llround(m(1, 0) * kOne);
  const auto tap = [](int64_t v, int n) {
    return static_cast<int>(std::clamp<int64_t>(v, 0, n - 1));
  };
  const size_t step = left.step[0];
  for (int y = 0; y < h; ++y) {
    uint8_t* out = aligned.ptr<uint8_t>(y);
    int64_t fx = std::llround((m(0, 1) * y + m(0, 2)) * kOne);
    int64_t fy = std::llround((m(1, 1) * y + m(1, 2)) * kOne);
    // Colour rows with AVX2: vector groups as far as they go (to a group
    // with a tap outside the image, or the row's end), then a group of
    // scalar pixels (border-clamped as needed), and again.
    int x = 0;
    for (;;) {
#ifdef RAVEN_HAVE_AVX2_TARGET
      if (cn == 3 && avx2) {
        const int stop = x + WarpRowBgrAvx2(left, w, h, fx, fy, dx_x, dy_x, out + 3 * x, w - x);
        fx += (stop - x) * dx_x;
        fy += (stop - x) * dy_x;
        x = stop;
      }
#endif
      if (x >= w) break;
      const int end = std::min(w, x + 8);
      for (; x < end; ++x, fx += dx_x, fy += dy_x) {
        const int64_t ix = fx >> 16, iy = fy >> 16;  // floor
        const int ax = static_cast<int>((fx >> 8) & 255), ay = static_cast<int>((fy >> 8) & 255);
        const int w00 = (256 - ax) * (256 - ay), w01 = ax * (256 - ay);
        const int w10 = (256 - ax) * ay, w11 = ax * ay;
        uint8_t* o = out + x * cn;
        if (cn == 3 && ix >= 0 && iy >= 0 && ix + 1 < w && iy + 1 < h) {
          // Inside: no clamping, the three channels unrolled.
          const uint8_t* p0 = left.data + static_cast<size_t>(iy) * step + static_cast<size_t>(ix) * 3;
          const uint8_t* p1 = p0 + step;
          o[0] = static_cast<uint8_t>((p0[0] * w00 + p0[3] * w01 + p1[0] * w10 + p1[3] * w11 + 32768) >> 16);
          o[1] = static_cast<uint8_t>((p0[1] * w00 + p0[4] * w01 + p1[1] * w10 + p1[4] * w11 + 32768) >> 16);
          o[2] = static_cast<uint8_t>((p0[2] * w00 + p0[5] * w01 + p1[2] * w10 + p1[5] * w11 + 32768) >> 16);
          continue;
        }
        const int x0 = tap(ix, w), x1 = tap(ix + 1, w);
        const int y0 = tap(iy, h), y1 = tap(iy + 1, h);
        const uint8_t* p00 = left.ptr<uint8_t>(y0) + x0 * cn;
        const uint8_t* p01 = left.ptr<uint8_t>(y0) + x1 * cn;
        const uint8_t* p10 = left.ptr<uint8_t>(y1) + x0 * cn;
        const uint8_t* p11 = left.ptr<uint8_t>(y1) + x1 * cn;
        for (int c = 0; c < cn; ++c)
          o[c] = static_cast<uint8_t>(
              (p00[c] * w00 + p01[c] * w01 + p10[c] * w10 + p11[c] * w11 + 32768) >> 16);
      }
    }
  }
}

std::string RegistrarOptions::Check() const {
  if (const std::string e = estimate.Check(); !e.empty()) return "estimate." + e;
  if (!(min_confidence >= 0 && min_confidence <= 1)) return "min_confidence: must be in [0, 1]";
  if (!(smoothing_floor > 0 && smoothing_floor <= 1)) return "smoothing_floor: must be in (0, 1]";
  if (!(reset_jump_px > 0)) return "reset_jump_px: must be > 0";
  if (estimate_every < 1) return "estimate_every: must be >= 1";
  return {};
}

Registrar::Registrar(const RegistrarOptions& options) : options_(options) {
  if (const std::string e = options_.Check(); !e.empty())
    throw std::invalid_argument("RegistrarOptions." + e);
}

void Registrar::Reset() {
  state_ = RegistrationState{};
  since_estimate_ = 0;
  confidence_sum_ = 0;
}

const RegistrationState& Registrar::Update(const cv::Mat& left, const cv::Mat& right) {
  ++state_.frames;
  state_.estimated = !state_.have_good || since_estimate_ + 1 >= options_.estimate_every;
  if (!state_.estimated) {
    ++since_estimate_;
    state_.held = true;
    return state_;
  }
  since_estimate_ = 0;
  if (options_.track && state_.have_good) {
    TrackRegistration(left, right, state_.shift_px, state_.roll_deg, options_.estimate, workspace_,
                      state_.frame);
    if (state_.frame.confidence < options_.min_confidence || !state_.frame.valid())
      EstimateRegistration(left, right, options_.estimate, workspace_, state_.frame);
  } else {
    EstimateRegistration(left, right, options_.estimate, workspace_, state_.frame);
  }
  const RegistrationEstimate& e = state_.frame;
  state_.held = e.confidence < options_.min_confidence || !e.valid();
  if (state_.held) return state_;
  if (!state_.have_good) {
    state_.shift_px = e.shift_px;
    state_.roll_deg = e.roll_deg;
    if (e.infinity_valid) state_.disparity_offset_px = e.infinity_disparity_px;
    state_.have_good = true;
    confidence_sum_ = e.confidence;
    return state_;
  }
  // Compare in pixels at the outer columns, where a roll change shows most.
  const double half = 0.5 * (left.cols - 1);
  const double jump =
      std::abs(e.shift_px - state_.shift_px) +
      std::abs(std::tan(e.roll_deg * kDegToRad) - std::tan(state_.roll_deg * kDegToRad)) * half;
  // The running confidence-weighted mean (or a reset: the rig was knocked).
  double gain = 1.0;
  if (jump > options_.reset_jump_px) {
    confidence_sum_ = e.confidence;
  } else {
    confidence_sum_ += e.confidence;
    gain = std::max(e.confidence / confidence_sum_, options_.smoothing_floor * e.confidence);
  }
  state_.shift_px += gain * (e.shift_px - state_.shift_px);
  state_.roll_deg += gain * (e.roll_deg - state_.roll_deg);
  // The far background changes with the view: smoothed more slowly.
  if (e.infinity_valid)
    state_.disparity_offset_px +=
        0.5 * gain * (e.infinity_disparity_px - state_.disparity_offset_px);
  return state_;
}

}  // namespace raven
