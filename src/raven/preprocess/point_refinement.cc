#include "raven/preprocess/point_refinement.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <numbers>
#include <stdexcept>

#include <opencv2/core/hal/intrin.hpp>

namespace raven {
namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;
// Columns of padding after the left green plane: the SAD search reads at
// most 15 bytes past a row's last needed pixel (hi <= W - 1 - r - x).
constexpr int kSadPad = 16;

// Bilinear sample of an 8-bit plane; the caller keeps (x, y) inside
// [0, cols - 1) x [0, rows - 1).
inline float Bilinear(const cv::Mat& plane, double x, double y) {
  const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
  const float ax = static_cast<float>(x - x0), ay = static_cast<float>(y - y0);
  const uint8_t* p = plane.ptr<uint8_t>(y0) + x0;
  const uint8_t* q = p + plane.step[0];
  return (1 - ay) * ((1 - ax) * p[0] + ax * p[1]) + ay * ((1 - ax) * q[0] + ax * q[1]);
}

struct Fit {
  double intercept = 0, slope = 0;
  bool ok = false;
};

// Weighted least-squares line v = intercept + slope * (u - centre).
Fit WeightedLine(const std::vector<RegistrationPoint>& pts, const std::vector<double>& v,
                 const std::vector<double>& w, double centre) {
  double sw = 0, su = 0, sv = 0;
  for (size_t k = 0; k < pts.size(); ++k) {
    if (w[k] <= 0) continue;
    sw += w[k];
    su += w[k] * (pts[k].left.x - centre);
    sv += w[k] * v[k];
  }
  Fit f;
  if (sw <= 0) return f;
  const double mu = su / sw, mv = sv / sw;
  double suu = 0, suv = 0;
  for (size_t k = 0; k < pts.size(); ++k) {
    if (w[k] <= 0) continue;
    const double du = pts[k].left.x - centre - mu;
    suu += w[k] * du * du;
    suv += w[k] * du * (v[k] - mv);
  }
  if (!(suu > 0)) return f;
  f.slope = suv / suu;
  f.intercept = mv - f.slope * mu;
  f.ok = true;
  return f;
}

}  // namespace

std::string PointRefinementOptions::Check() const {
  if (grid_cols < 2 || grid_rows < 1) return "grid_cols/grid_rows: need at least 2 x 1 cells";
  if (patch_radius < 1 || patch_radius > 15) return "patch_radius: must be in [1, 15]";
  if (min_gradient < 0) return "min_gradient: must be >= 0";
  if (max_disparity_px >= 0 && max_disparity_px < min_disparity_px)
    return "max_disparity_px: must be >= min_disparity_px (or < 0 for a fraction of the width)";
  if (!(max_disparity_fraction > 0 && max_disparity_fraction < 1))
    return "max_disparity_fraction: must be in (0, 1)";
  if (!(uniqueness > 0 && uniqueness <= 1)) return "uniqueness: must be in (0, 1]";
  if (lk_iterations < 1) return "lk_iterations: must be >= 1";
  if (vertical_search_px < 0 || vertical_search_px > 8) return "vertical_search_px: must be in [0, 8]";
  if (!(lk_tolerance_px > 0)) return "lk_tolerance_px: must be > 0";
  if (!(max_vertical_step_px > 0)) return "max_vertical_step_px: must be > 0";
  if (!(huber_px > 0) || !(outlier_px > 0)) return "huber_px/outlier_px: must be > 0";
  if (min_points < 3) return "min_points: must be >= 3";
  return {};
}

void PrepareRegistrationPoints(const cv::Mat& left, const cv::Mat& right,
                               const PointRefinementOptions& o, PointRefinementWorkspace& ws) {
  if (left.type() != CV_8UC3 || right.type() != CV_8UC3 || left.size() != right.size())
    throw std::invalid_argument("PrepareRegistrationPoints: need two CV_8UC3 images of one size");
  if (const std::string e = o.Check(); !e.empty())
    throw std::invalid_argument("PointRefinementOptions." + e);
  // Green carries most of the luminance of a Bayer camera and needs no
  // conversion: one channel out of three.
  // The left plane is padded on the right by kSadPad columns so that the
  // SAD search's vector loads never leave the buffer (and need no tail).
  ws.left_padded.create(left.rows, left.cols + kSadPad, CV_8UC1);
  ws.left_padded.colRange(left.cols, left.cols + kSadPad).setTo(0);
  ws.left_green = ws.left_padded.colRange(0, left.cols);
  cv::extractChannel(left, ws.left_green, 1);
  cv::extractChannel(right, ws.right_green, 1);
  ws.candidates.clear();
  ws.rounds = 0;
  const cv::Mat& R = ws.right_green;
  const int W = right.cols, H = right.rows, r = o.patch_radius, side = 2 * r + 1;
  const size_t area = static_cast<size_t>(side) * side;
  const size_t cells = static_cast<size_t>(o.grid_rows) * o.grid_cols;
  ws.patch.resize(cells * area);
  ws.grad_x.resize(cells * area);
  ws.grad_y.resize(cells * area);
  ws.sample.resize(area);
  if (W < 2 * r + 6 || H < 2 * r + 6) return;
  const int margin = r + 1;
  for (int gr = 0; gr < o.grid_rows; ++gr) {
    for (int gc = 0; gc < o.grid_cols; ++gc) {
      const int x0 = std::max(margin, gc * W / o.grid_cols);
      const int x1 = std::min(W - margin - 1, (gc + 1) * W / o.grid_cols);
      const int y0 = std::max(margin, gr * H / o.grid_rows);
      const int y1 = std::min(H - margin - 1, (gr + 1) * H / o.grid_rows);
      int best = -1, bx = 0, by = 0;
      for (int y = y0; y < y1; ++y) {
        const uint8_t* row = R.ptr<uint8_t>(y);
        const uint8_t* up = R.ptr<uint8_t>(y - 1);
        const uint8_t* down = R.ptr<uint8_t>(y + 1);
        for (int x = x0; x < x1; ++x) {
          const int gx = std::abs(row[x + 1] - row[x - 1]);
          const int gy = std::abs(down[x] - up[x]);
          const int score = std::min(gx, gy);
          if (score > best) {
            best = score;
            bx = x;
            by = y;
          }
        }
      }
      if (best < o.min_gradient) continue;

      // The template: the right patch and its gradients (inverse
      // compositional Lucas-Kanade keeps them and the Hessian fixed).
      PointCandidate c;
      c.x = bx;
      c.y = by;
      c.offset = ws.candidates.size() * area;
      float* patch = &ws.patch[c.offset];
      float* gxs = &ws.grad_x[c.offset];
      float* gys = &ws.grad_y[c.offset];
      for (int i = -r; i <= r; ++i) {
        const uint8_t* row = R.ptr<uint8_t>(by + i);
        const uint8_t* up = R.ptr<uint8_t>(by + i - 1);
        const uint8_t* down = R.ptr<uint8_t>(by + i + 1);
        for (int j = -r; j <= r; ++j) {
          const size_t k = static_cast<size_t>(i + r) * side + (j + r);
          patch[k] = row[bx + j];
          gxs[k] = 0.5f * (row[bx + j + 1] - row[bx + j - 1]);
          gys[k] = 0.5f * (down[bx + j] - up[bx + j]);
          c.mean += patch[k];
        }
      }
      c.mean /= area;
      for (size_t k = 0; k < area; ++k) {
        c.variance += (patch[k] - c.mean) * (patch[k] - c.mean);
        c.hxx += gxs[k] * gxs[k];
        c.hxy += gxs[k] * gys[k];
        c.hyy += gys[k] * gys[k];
      }
      c.det = c.hxx * c.hyy - c.hxy * c.hxy;
      if (!(c.det > 1e-6 * (c.hxx + c.hyy) * (c.hxx + c.hyy)) || c.variance <= 0) continue;
      ws.candidates.push_back(c);
    }
  }
}

namespace {

// SAD of the template row pixels against the left row for every disparity
// of [lo, lo + n): sad[d - lo] += |a[j] - b[j + d - lo]| over the patch,
// vectorised across disparities (16 at a time).
void AccumulateSad(const uint8_t* a, const uint8_t* b, int side, int n, uint16_t* sad) {
  for (int j = 0; j < side; ++j) {
    const uint8_t av = a[j];
    const uint8_t* bj = b + j;
#if CV_SIMD128
    // Whole vectors only: the buffers are padded (kSadPad) past n.
    const cv::v_uint8x16 va = cv::v_setall_u8(av);
    for (int d = 0; d < n; d += 16) {
      const cv::v_uint8x16 diff = cv::v_absdiff(va, cv::v_load(bj + d));
      cv::v_uint16x8 lo16, hi16;
      cv::v_expand(diff, lo16, hi16);
      cv::v_store(sad + d, cv::v_load(sad + d) + lo16);
      cv::v_store(sad + d + 8, cv::v_load(sad + d + 8) + hi16);
    }
#else
    for (int d = 0; d < n; ++d) sad[d] = static_cast<uint16_t>(sad[d] + std::abs(av - bj[d]));
#endif
  }
}

}  // namespace

PointRefinementResult RefineRegistrationByPoints(double shift_px, double roll_deg,
                                                 const PointRefinementOptions& o,
                                                 PointRefinementWorkspace& ws) {
  if (const std::string e = o.Check(); !e.empty())
    throw std::invalid_argument("PointRefinementOptions." + e);
  PointRefinementResult result;
  const cv::Mat& L = ws.left_green;
  if (L.empty()) throw std::invalid_argument("RefineRegistrationByPoints: call PrepareRegistrationPoints first");
  const int W = L.cols, H = L.rows, r = o.patch_radius, side = 2 * r + 1;
  const size_t area = static_cast<size_t>(side) * side;
  const double cx = 0.5 * (W - 1), cy = 0.5 * (H - 1);
  const double t = std::tan(roll_deg * kDegToRad);
  const double stretch = 1.0 / std::cos(roll_deg * kDegToRad) - 1.0;
  const double cr = std::cos(roll_deg * kDegToRad), sr = std::sin(roll_deg * kDegToRad);
  const int dmin = o.min_disparity_px;
  const int dmax = o.max_disparity_px >= 0
                       ? o.max_disparity_px
                       : std::max(dmin, static_cast<int>(o.max_disparity_fraction * W));
  const bool narrow = ws.rounds > 0;
  ws.offset_x.resize(area);
  ws.offset_y.resize(area);
  for (int i = -r; i <= r; ++i)
    for (int j = -r; j <= r; ++j) {
      const size_t k = static_cast<size_t>(i + r) * side + (j + r);
      ws.offset_x[k] = cr * j - sr * i;
      ws.offset_y[k] = sr * j + cr * i;
    }
  ++ws.rounds;
  ws.points.clear();
  // +16: the vector loop fills whole vectors past the range's end.
  ws.sad.resize(static_cast<size_t>(dmax - dmin + 1) + 16);

  for (PointCandidate& c : ws.candidates) {
    const bool had = c.matched;
    c.matched = false;
    if (narrow && !had) continue;  // lost in the first round: not found now either
    const int bx = c.x, by = c.y;
    const float* patch = &ws.patch[c.offset];
    const float* gxs = &ws.grad_x[c.offset];
    const float* gys = &ws.grad_y[c.offset];

    // Coarse match: SAD along the predicted left row over the disparity
    // range (after the first round, near the disparity found there).
    const double predicted = by + shift_px + t * (bx - cx) + stretch * (by - cy);
    const int predicted_row = static_cast<int>(std::lround(predicted));
    // The first round also searches rows near the prediction: a band
    // estimate thrown off by a near object (its parallax) can be a pixel or
    // two out at the outer columns.
    const int rows_around = narrow ? 0 : o.vertical_search_px;
    int lo = std::max(dmin, r - bx), hi = std::min(dmax, W - 1 - r - bx);
    if (narrow) {
      lo = std::max(lo, c.last_disparity - 2);
      hi = std::min(hi, c.last_disparity + 2);
    }
    if (lo > hi) continue;
    const int n = hi - lo + 1;
    int best_d = 0, best_row = predicted_row;
    unsigned best_sad = std::numeric_limits<unsigned>::max(), second = best_sad;
    for (int row0 = predicted_row - rows_around; row0 <= predicted_row + rows_around; ++row0) {
      if (row0 - r < 0 || row0 + r > H - 1) continue;
      std::fill(ws.sad.begin(), ws.sad.begin() + n + 16, uint16_t{0});
      for (int i = -r; i <= r; ++i) {
        const uint8_t* a = ws.right_green.ptr<uint8_t>(by + i) + bx - r;
        const uint8_t* b = L.ptr<uint8_t>(row0 + i) + bx - r + lo;
        // Lanes past hi read the padding: their sums are never looked at.
        AccumulateSad(a, b, side, n, ws.sad.data());
      }
      int row_best = 0;
      unsigned row_min = std::numeric_limits<unsigned>::max(), row_second = row_min;
      for (int k = 0; k < n; ++k)
        if (ws.sad[k] < row_min) {
          row_min = ws.sad[k];
          row_best = k;
        }
      for (int k = 0; k < n; ++k)
        if (std::abs(k - row_best) > 1) row_second = std::min<unsigned>(row_second, ws.sad[k]);
      if (row_min < best_sad) {
        best_sad = row_min;
        best_d = row_best + lo;
        best_row = row0;
        second = row_second;
      }
    }
    if (best_sad == std::numeric_limits<unsigned>::max()) continue;
    if (!narrow && second != std::numeric_limits<unsigned>::max() &&
        static_cast<double>(best_sad) >= o.uniqueness * static_cast<double>(second))
      continue;

    // Fine match: the translation by inverse-compositional Lucas-Kanade
    // (template gradients and Hessian fixed), the left patch sampled on a
    // grid rotated by the current roll and normalised to the template's
    // mean and contrast each iteration (the cameras' gains differ, thesis
    // 4.4.1). A four-parameter variant (adding a horizontal shear and scale
    // for surfaces slanted in depth) was measured worse: its bilinear-surface
    // gradients are too coarse on 7x7 patches.
    double dx = best_d;
    double dy = narrow ? shift_px + t * (bx + best_d - cx) + stretch * (by - cy)
                       : best_row - by + (predicted - predicted_row);
    const double dy0 = dy;
    bool ok = true;
    const double inv_det = 1.0 / c.det;
    const double reach = r * 1.5 + 1;
    for (int it = 0; it < o.lk_iterations && ok; ++it) {
      if (bx + dx - reach < 0 || bx + dx + reach >= W - 1 || by + dy - reach < 0 ||
          by + dy + reach >= H - 1) {
        ok = false;
        break;
      }
      // The rotated grid's offsets are the same for every point: only the
      // base position moves.
      const double base_x = bx + dx, base_y = by + dy;
      float sum_i = 0;
      for (size_t k = 0; k < area; ++k) {
        const float v = Bilinear(L, base_x + ws.offset_x[k], base_y + ws.offset_y[k]);
        ws.sample[k] = v;
        sum_i += v;
      }
      const double mean_i = sum_i / static_cast<double>(area);
      float var_f = 0;
      for (size_t k = 0; k < area; ++k) {
        const float dv = ws.sample[k] - static_cast<float>(mean_i);
        var_f += dv * dv;
      }
      const double var_i = var_f;
      if (!(var_i > 0)) {
        ok = false;
        break;
      }
      const double gain = std::sqrt(c.variance / var_i);
      float bxf = 0, byf = 0;
      const float gf = static_cast<float>(gain), mi = static_cast<float>(mean_i),
                  mt = static_cast<float>(c.mean);
      for (size_t k = 0; k < area; ++k) {
        const float e = (ws.sample[k] - mi) * gf - (patch[k] - mt);
        bxf += gxs[k] * e;
        byf += gys[k] * e;
      }
      const double bxs = bxf, bys = byf;
      // The template's frame is the rotated one: turn the step back into
      // image axes.
      const double ux = inv_det * (c.hyy * bxs - c.hxy * bys);
      const double uy = inv_det * (-c.hxy * bxs + c.hxx * bys);
      dx -= cr * ux - sr * uy;
      dy -= sr * ux + cr * uy;
      if (std::abs(dy - dy0) > o.max_vertical_step_px || std::abs(dx - best_d) > 2.0) ok = false;
      if (std::abs(ux) < o.lk_tolerance_px && std::abs(uy) < o.lk_tolerance_px) break;
    }
    if (!ok) continue;
    c.matched = true;
    c.last_disparity = static_cast<int>(std::lround(dx));
    RegistrationPoint p;
    p.right = {static_cast<double>(bx), static_cast<double>(by)};
    p.left = {bx + dx, by + dy};
    ws.points.push_back(p);
  }
  result.points = static_cast<int>(ws.points.size());
  if (result.points < o.min_points) return result;

  // Robust line through the vertical offsets against the left column.
  const size_t n = ws.points.size();
  ws.residuals.assign(n, 0.0);
  ws.weights.assign(n, 1.0);
  std::vector<double>& v = ws.offsets;  // offsets, second-order term removed
  v.resize(n);
  for (size_t k = 0; k < n; ++k)
    v[k] = ws.points[k].left.y - ws.points[k].right.y - stretch * (ws.points[k].right.y - cy);
  Fit fit;
  for (int pass = 0; pass < 2; ++pass) {
    for (int irls = 0; irls < 6; ++irls) {
      fit = WeightedLine(ws.points, v, ws.weights, cx);
      if (!fit.ok) return result;
      for (size_t k = 0; k < n; ++k) {
        if (pass == 1 && ws.weights[k] == 0) continue;
        const double e = std::abs(v[k] - (fit.intercept + fit.slope * (ws.points[k].left.x - cx)));
        ws.residuals[k] = e;
        ws.weights[k] = e <= o.huber_px ? 1.0 : o.huber_px / e;
      }
    }
    // Drop the outliers and fit again.
    for (size_t k = 0; k < n; ++k)
      if (ws.residuals[k] > o.outlier_px) ws.weights[k] = 0;
  }
  fit = WeightedLine(ws.points, v, ws.weights, cx);
  if (!fit.ok) return result;
  double su = 0, suu = 0;
  int inliers = 0;
  for (size_t k = 0; k < n; ++k) {
    ws.points[k].inlier = ws.weights[k] > 0;
    if (!ws.points[k].inlier) continue;
    ++inliers;
    su += ws.points[k].left.x;
    suu += ws.points[k].left.x * ws.points[k].left.x;
    ws.residuals[inliers - 1] =
        std::abs(v[k] - (fit.intercept + fit.slope * (ws.points[k].left.x - cx)));
  }
  result.inliers = inliers;
  if (inliers < o.min_points) return result;
  std::nth_element(ws.residuals.begin(), ws.residuals.begin() + inliers / 2,
                   ws.residuals.begin() + inliers);
  result.residual_px = 1.4826 * ws.residuals[inliers / 2];
  const double mean_u = su / inliers;
  result.column_spread = std::sqrt(std::max(0.0, suu / inliers - mean_u * mean_u)) / W;
  result.shift_px = fit.intercept;
  result.roll_deg = std::atan(fit.slope) / kDegToRad;
  // Points bunched in a few columns cannot tell the roll.
  result.valid = result.column_spread >= 0.15;
  return result;
}

}  // namespace raven
