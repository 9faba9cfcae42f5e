#include "raven/calibration/crosshair_extraction.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#include <opencv2/imgproc.hpp>

namespace raven::calibration {
namespace {

struct Resolved {
  int arm = 0, background = 0, profile = 0;
};

Resolved Resolve(const CrosshairExtractionOptions& o, int width) {
  Resolved r;
  r.arm = o.arm_px > 0 ? o.arm_px : std::max(3, width / 40);
  r.background = o.background_px > 0 ? o.background_px : std::max(7, width / 16);
  if (r.background % 2 == 0) ++r.background;
  r.profile = o.profile_half_width_px > 0 ? o.profile_half_width_px : r.arm;
  return r;
}

// Mean of D over an arm: offsets 1..arm from the pixel in one direction.
cv::Mat ArmMean(const cv::Mat& darkness, int arm, int dx, int dy) {
  const int side = 2 * arm + 1;
  cv::Mat kernel = cv::Mat::zeros(dy != 0 ? side : 1, dx != 0 ? side : 1, CV_32F);
  for (int k = 1; k <= arm; ++k) {
    if (dx != 0) kernel.at<float>(0, arm + dx * k) = 1.0f / arm;
    if (dy != 0) kernel.at<float>(arm + dy * k, 0) = 1.0f / arm;
  }
  cv::Mat out;
  // filter2D correlates (no kernel flip), so offset +k reads pixel p + k.
  cv::filter2D(darkness, out, CV_32F, kernel, cv::Point(-1, -1), 0, cv::BORDER_REPLICATE);
  return out;
}

// Steps from (x, y) in direction (dx, dy) while the smoothed darkness stays
// above threshold; returns the number of steps taken (the arm's extent).
// Each step takes the darkest of the pixel and its two neighbours across
// the direction of travel: a thin bar straddling two pixel rows darkens
// each of them only partly, and would otherwise end the walk early.
// Thickness walks (across a bar) pass widen = false: near the crossing the
// neighbours would lie on the other bar.
int Extent(const cv::Mat& darkness, int x, int y, int dx, int dy, float threshold, int limit,
           bool widen = true) {
  int k = 0;
  while (k < limit) {
    const int xx = x + dx * (k + 1), yy = y + dy * (k + 1);
    if (xx < 0 || yy < 0 || xx >= darkness.cols || yy >= darkness.rows) break;
    float d = darkness.at<float>(yy, xx);
    for (int side : {-1, 1}) {
      if (!widen) break;
      const int sx = xx + side * dy, sy = yy + side * dx;  // across the direction of travel
      if (sx >= 0 && sy >= 0 && sx < darkness.cols && sy < darkness.rows)
        d = std::max(d, darkness.at<float>(sy, sx));
    }
    if (d < threshold) break;
    ++k;
  }
  return k;
}

struct ProfileCentroid {
  double along = 0;    // row (vertical bar) or column (horizontal bar) of the profile
  double across = 0;   // the bar's centre across it (half-area point of the darkness)
  double weight = 0;   // total darkness
};

// The centre of a bar from the grey profile across it, the profile centred
// on the pixel nearest `centre`. vertical_bar: the
// profile runs along a row (x varies) at row `along`.
std::optional<ProfileCentroid> Centroid(const cv::Mat& gray, bool vertical_bar, int along,
                                        double centre, int half_width, double min_depth) {
  const int c = static_cast<int>(std::lround(centre));
  const int n = vertical_bar ? gray.cols : gray.rows;
  if (c - half_width < 0 || c + half_width >= n) return std::nullopt;
  if (along < 0 || along >= (vertical_bar ? gray.rows : gray.cols)) return std::nullopt;
  std::vector<float> g(2 * half_width + 1);
  for (int k = -half_width; k <= half_width; ++k)
    g[k + half_width] = vertical_bar ? gray.at<float>(along, c + k) : gray.at<float>(c + k, along);
  // The local background: the mean of the two outermost samples on each
  // side (the card on both sides of the bar). A mean, not a maximum: the
  // maximum of noisy samples sits above the card's level, and any offset of
  // the baseline pulls the estimate towards the window's centre.
  const double baseline = 0.25 * (g[0] + g[1] + g[g.size() - 1] + g[g.size() - 2]);
  const double darkest = *std::min_element(g.begin(), g.end());
  const double depth = baseline - darkest;
  if (depth < min_depth) return std::nullopt;
  // The bar's centre is where the darkness profile is cut into two halves of
  // equal area (its median), found from cumulative sums. A pixel's value is
  // the bar's darkness integrated over the pixel, so the cumulative sums at
  // pixel edges are the exact integrals of the continuous profile; the
  // half-area point between two edges is then exact wherever the profile is
  // flat across that pixel (inside any bar wider than ~1.5 px). The
  // centroid, by contrast, of an area-sampled bar of non-integer width is
  // biased towards pixel centres (0.04 px for a 2.5 px bar at phase 0.3).
  // Darkness is taken unclipped: the card's noise is zero-mean.
  std::vector<double> w(g.size());
  double sum = 0;
  for (size_t k = 0; k < g.size(); ++k) {
    w[k] = baseline - g[k];
    sum += w[k];
  }
  if (!(sum > 0)) return std::nullopt;
  const double half = 0.5 * sum;
  double cumulative = 0;  // integral up to the left edge of sample k
  double median = c;
  for (size_t k = 0; k < g.size(); ++k) {
    if (cumulative + w[k] >= half && w[k] > 0) {
      median = (c - half_width + static_cast<double>(k) - 0.5) + (half - cumulative) / w[k];
      break;
    }
    cumulative += w[k];
  }
  return ProfileCentroid{static_cast<double>(along), median, sum};
}

struct Line {
  double at_origin = 0;  // across-coordinate at along = origin
  double slope = 0;      // d across / d along
  double rms = 0;
  int used = 0;
};

// Weighted least squares across = a + b (along - origin). With one or two
// profiles (a small or aliased cross whose arms give few clean rows) the
// bar is taken as straight along its axis (b = 0): a camera's roll tilts a
// bar by well under a pixel over such a short arm.
std::optional<Line> FitLine(const std::vector<ProfileCentroid>& points, double origin) {
  if (points.empty()) return std::nullopt;
  if (points.size() < 3) {
    Line line;
    double sw = 0, sa = 0;
    for (const ProfileCentroid& p : points) {
      sw += p.weight;
      sa += p.weight * p.across;
    }
    line.at_origin = sa / sw;
    double ss = 0;
    for (const ProfileCentroid& p : points) ss += (p.across - line.at_origin) * (p.across - line.at_origin);
    line.rms = std::sqrt(ss / points.size());
    line.used = static_cast<int>(points.size());
    return line;
  }
  double sw = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (const ProfileCentroid& p : points) {
    const double x = p.along - origin;
    sw += p.weight;
    sx += p.weight * x;
    sy += p.weight * p.across;
    sxx += p.weight * x * x;
    sxy += p.weight * x * p.across;
  }
  const double det = sw * sxx - sx * sx;
  if (!(det > 1e-9 * sw * sw)) return std::nullopt;
  Line line;
  line.slope = (sw * sxy - sx * sy) / det;
  line.at_origin = (sy - line.slope * sx) / sw;
  double ss = 0;
  for (const ProfileCentroid& p : points) {
    const double r = p.across - (line.at_origin + line.slope * (p.along - origin));
    ss += r * r;
  }
  line.rms = std::sqrt(ss / points.size());
  line.used = static_cast<int>(points.size());
  return line;
}

}  // namespace

std::string CrosshairExtractionOptions::Check() const {
  if (arm_px < 0 || arm_px > 512) return "arm_px: must be in [0, 512] (0 = automatic)";
  if (background_px < 0 || background_px > 1025)
    return "background_px: must be in [0, 1025] (0 = automatic)";
  if (profile_half_width_px < 0 || profile_half_width_px > 512)
    return "profile_half_width_px: must be in [0, 512] (0 = arm_px)";
  if (!(min_contrast > 0 && min_contrast < 255)) return "min_contrast: must be in (0, 255) levels";
  if (search_window && (search_window->width <= 0 || search_window->height <= 0))
    return "search_window: must have a positive size";
  return {};
}

const char* ToString(CrosshairStatus status) {
  switch (status) {
    case CrosshairStatus::kFound: return "found";
    case CrosshairStatus::kNoContrast: return "no cross-hair contrast above min_contrast";
    case CrosshairStatus::kLineFitFailed: return "too few bar profiles for the line fits";
  }
  return "unknown";
}

CrosshairExtraction ExtractCrosshair(const cv::Mat& image,
                                     const CrosshairExtractionOptions& options) {
  if (const std::string e = options.Check(); !e.empty())
    throw std::invalid_argument("CrosshairExtractionOptions: " + e);
  if (image.empty()) throw std::invalid_argument("ExtractCrosshair: empty image");
  if (image.type() != CV_8UC3 && image.type() != CV_8UC1)
    throw std::invalid_argument("ExtractCrosshair: expected CV_8UC3 or CV_8UC1");
  const Resolved r = Resolve(options, image.cols);
  if (image.cols < 2 * r.arm + 3 || image.rows < 2 * r.arm + 3)
    throw std::invalid_argument("ExtractCrosshair: image smaller than the cross response");

  cv::Mat gray;
  if (image.channels() == 3) {
    cv::transform(image, gray, cv::Matx13f(1.0f / 3, 1.0f / 3, 1.0f / 3));
    gray.convertTo(gray, CV_32F);
  } else {
    image.convertTo(gray, CV_32F);
  }
  cv::Mat closed;
  cv::morphologyEx(gray, closed, cv::MORPH_CLOSE,
                   cv::getStructuringElement(cv::MORPH_RECT, cv::Size(r.background, r.background)),
                   cv::Point(-1, -1), 1, cv::BORDER_REPLICATE);
  cv::Mat darkness = closed - gray;
  cv::GaussianBlur(darkness, darkness, cv::Size(0, 0), 0.7);

  cv::Mat response = ArmMean(darkness, r.arm, -1, 0);
  cv::min(response, ArmMean(darkness, r.arm, 1, 0), response);
  cv::min(response, ArmMean(darkness, r.arm, 0, -1), response);
  cv::min(response, ArmMean(darkness, r.arm, 0, 1), response);
  cv::Rect window(r.arm, r.arm, image.cols - 2 * r.arm, image.rows - 2 * r.arm);
  if (options.search_window) window &= *options.search_window;

  CrosshairExtraction result;
  if (window.empty()) return result;
  double peak = 0;
  cv::Point at;
  cv::minMaxLoc(response(window), nullptr, &peak, nullptr, &at);
  result.coarse_px = at + window.tl();
  result.contrast = peak;
  if (!(peak >= options.min_contrast)) {
    result.status = CrosshairStatus::kNoContrast;
    return result;
  }

  // The arms' extents and the bars' thickness, from the smoothed darkness.
  const int ix0 = result.coarse_px.x, iy0 = result.coarse_px.y;
  const float half = static_cast<float>(0.5 * peak);
  const int limit = std::max(image.cols, image.rows);
  const int ext_left = Extent(darkness, ix0, iy0, -1, 0, half, limit);
  const int ext_right = Extent(darkness, ix0, iy0, 1, 0, half, limit);
  const int ext_up = Extent(darkness, ix0, iy0, 0, -1, half, limit);
  const int ext_down = Extent(darkness, ix0, iy0, 0, 1, half, limit);
  // Thickness of the horizontal bar two thirds along its right arm, and of
  // the vertical bar two thirds up: far enough from the crossing that the
  // other bar's blurred edge is not counted in (on a 5 px arm, halfway is
  // still within it); the crossing region to skip is half of it.
  const int hx = ix0 + std::max(1, (2 * ext_right + 2) / 3);
  const int vy = iy0 - std::max(1, (2 * ext_up + 2) / 3);
  const int thick_h = 1 + Extent(darkness, hx, iy0, 0, -1, half, limit, false) +
                      Extent(darkness, hx, iy0, 0, 1, half, limit, false);
  const int thick_v = 1 + Extent(darkness, ix0, vy, -1, 0, half, limit, false) +
                      Extent(darkness, ix0, vy, 1, 0, half, limit, false);
  const int half_width = std::max(r.profile, std::max(thick_h, thick_v) + 2);
  const double min_depth = 0.5 * options.min_contrast;

  double cx = ix0, cy = iy0;
  Line vertical, horizontal;
  for (int iteration = 0; iteration < 4; ++iteration) {
    const int ix = static_cast<int>(std::lround(cx)), iy = static_cast<int>(std::lround(cy));
    // Vertical bar: profiles along rows, above and below the horizontal bar,
    // short of the arm ends (whose blur would bias nothing but adds noise).
    std::vector<ProfileCentroid> v_points, h_points;
    const int gap_v = (thick_h + 1) / 2 + 1, gap_h = (thick_v + 1) / 2 + 1;
    for (int k = -ext_up; k <= ext_down; ++k) {
      if (std::abs(k) < gap_v) continue;
      const double centre = cx + vertical.slope * (iy + k - cy);
      if (auto p = Centroid(gray, true, iy + k, centre, half_width, min_depth)) v_points.push_back(*p);
    }
    for (int k = -ext_left; k <= ext_right; ++k) {
      if (std::abs(k) < gap_h) continue;
      const double centre = cy + horizontal.slope * (ix + k - cx);
      if (auto p = Centroid(gray, false, ix + k, centre, half_width, min_depth)) h_points.push_back(*p);
    }
    const auto v_line = FitLine(v_points, cy);
    const auto h_line = FitLine(h_points, cx);
    if (!v_line || !h_line) {
      result.status = CrosshairStatus::kLineFitFailed;
      return result;
    }
    vertical = *v_line;
    horizontal = *h_line;
    // x - cx = A + a (y - cy), y - cy = B + b (x - cx): the lines' crossing.
    const double a = vertical.slope, b = horizontal.slope;
    const double A = vertical.at_origin - cx, B = horizontal.at_origin - cy;
    const double dx = (A + a * B) / (1.0 - a * b);
    const double dy = B + b * dx;
    cx += dx;
    cy += dy;
    if (std::abs(dx) < 1e-3 && std::abs(dy) < 1e-3) break;
  }
  result.status = CrosshairStatus::kFound;
  result.centre_px = {cx, cy};
  result.vertical_slope = vertical.slope;
  result.horizontal_slope = horizontal.slope;
  result.profiles_used = vertical.used + horizontal.used;
  result.line_rms_px = std::sqrt((vertical.rms * vertical.rms * vertical.used +
                                  horizontal.rms * horizontal.rms * horizontal.used) /
                                 result.profiles_used);
  return result;
}

}  // namespace raven::calibration
