#include "raven/stopgo/validation.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace raven::stopgo {
namespace {

// The q-quantile (0..1) of values by selection (reorders values), nearest rank.
float Quantile(std::vector<float>& values, double q) {
  const size_t k = std::min(values.size() - 1, static_cast<size_t>(q * static_cast<double>(values.size() - 1) + 0.5));
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(k), values.end());
  return values[k];
}

bool InsideWorld(const FeaturePoint& p, const ValidationOptions& o) {
  return std::abs(p.x_m) <= o.max_abs_x_m && p.z_m >= o.min_z_m && p.z_m <= o.max_z_m &&
         p.y_m <= o.max_y_m;
}

}  // namespace

std::string ValidationOptions::Check() const {
  if (!(max_abs_x_m > 0)) return "max_abs_x_m: must be > 0";
  if (!(min_z_m > 0)) return "min_z_m: must be > 0";
  if (!(max_z_m > min_z_m)) return "max_z_m: must be > min_z_m";
  if (!std::isfinite(max_y_m)) return "max_y_m: must be finite";
  if (!(height_bin_m >= 0) || !std::isfinite(height_bin_m)) return "height_bin_m: must be >= 0 (0 = automatic)";
  if (!(min_auto_bin_m > 0)) return "min_auto_bin_m: must be > 0";
  if (!(max_auto_bin_m >= min_auto_bin_m) || !std::isfinite(max_auto_bin_m))
    return "max_auto_bin_m: must be finite and >= min_auto_bin_m";
  if (!(min_peak_share >= 0 && min_peak_share <= 1)) return "min_peak_share: must be in [0, 1]";
  if (min_peak_points < 1) return "min_peak_points: must be >= 1";
  if (!(below_margin_m >= 0) || !std::isfinite(below_margin_m)) return "below_margin_m: must be >= 0";
  if (!(ground_clearance_m >= 0) || !std::isfinite(ground_clearance_m)) return "ground_clearance_m: must be >= 0";
  if (max_bins < 3) return "max_bins: must be >= 3";
  return {};
}

double AutomaticHeightBin(const std::vector<FeaturePoint>& points, const ValidationOptions& options,
                          ValidationWorkspace& ws) {
  if (points.empty()) return options.max_auto_bin_m;
  std::vector<float>& v = ws.values;
  // Height change of one disparity pixel: y = k / d at a fixed pixel, so
  // |dy / dd| = |y| / d.
  v.clear();
  for (const FeaturePoint& p : points)
    if (p.disparity_px > 0) v.push_back(std::abs(p.y_m) / static_cast<float>(p.disparity_px));
  const double resolution = v.empty() ? 0.0 : static_cast<double>(Quantile(v, 0.5));
  return std::clamp(resolution, options.min_auto_bin_m, options.max_auto_bin_m);
}

int FirstSignificantPeak(const std::vector<int>& counts, int min_count) {
  const int n = static_cast<int>(counts.size());
  for (int i = 0; i < n; ++i) {
    const int c = counts[i];
    if (c < min_count) continue;
    if (i > 0 && counts[i - 1] > c) continue;  // on the far side of a higher bin
    // The plateau of equal counts starting here must be followed by a
    // lower bin (or the end).
    int j = i;
    while (j + 1 < n && counts[j + 1] == c) ++j;
    if (j + 1 >= n || counts[j + 1] < c) return i;
    i = j;  // the counts rise after the plateau: continue from its end
  }
  return -1;
}

ValidationResult ValidatePoints(std::vector<FeaturePoint>& points, const ValidationOptions& options,
                                ValidationWorkspace& ws) {
  if (const std::string e = options.Check(); !e.empty())
    throw std::invalid_argument("ValidatePoints: " + e);
  ValidationResult result;
  result.input = static_cast<int>(points.size());

  // 1. World limits (Figure A.10).
  const auto world_end = std::remove_if(points.begin(), points.end(),
                                        [&](const FeaturePoint& p) { return !InsideWorld(p, options); });
  result.removed_world = static_cast<int>(points.end() - world_end);
  points.erase(world_end, points.end());

  // 2. Ground plane (Figure A.8).
  if (options.remove_below_ground && !points.empty()) {
    double bin = options.height_bin_m > 0 ? options.height_bin_m : AutomaticHeightBin(points, options, ws);
    float y_min = points.front().y_m, y_max = y_min;
    for (const FeaturePoint& p : points) {
      y_min = std::min(y_min, p.y_m);
      y_max = std::max(y_max, p.y_m);
    }
    const double span = static_cast<double>(y_max) - y_min;
    if (span / bin + 1 > options.max_bins) bin = span / (options.max_bins - 1);
    const int bins = std::max(1, static_cast<int>(std::floor(span / bin)) + 1);
    ws.counts.assign(static_cast<size_t>(bins), 0);
    auto bin_of = [&](float y) {
      return std::clamp(static_cast<int>(std::floor((static_cast<double>(y) - y_min) / bin)), 0, bins - 1);
    };
    for (const FeaturePoint& p : points) ++ws.counts[static_cast<size_t>(bin_of(p.y_m))];
    result.bin_m = bin;
    result.bins = bins;
    const int min_count = std::max(
        options.min_peak_points,
        static_cast<int>(std::ceil(options.min_peak_share * static_cast<double>(points.size()))));
    const int peak = FirstSignificantPeak(ws.counts, min_count);
    if (peak >= 0) {
      // Refine: the median height of the peak bin and its two neighbours.
      std::vector<float>& near_peak = ws.values;
      near_peak.clear();
      for (const FeaturePoint& p : points)
        if (std::abs(bin_of(p.y_m) - peak) <= 1) near_peak.push_back(p.y_m);
      result.ground_found = true;
      result.peak_bin = peak;
      result.ground_y_m = Quantile(near_peak, 0.5);
      result.cut_y_m = result.ground_y_m - options.below_margin_m;
      const double road_top = result.ground_y_m + options.ground_clearance_m;
      const auto ground_end = std::remove_if(points.begin(), points.end(), [&](const FeaturePoint& p) {
        const double y = p.y_m;
        // The highest true height the point can have: y is proportional to
        // 1 / d, and the true disparity is within half a pixel of d.
        const double d = p.disparity_px;
        const double highest = d <= 0 ? y : y < 0 ? y * d / (d + 0.5) : y * d / (d - 0.5);
        if (highest < result.cut_y_m) return true;                     // below the ground (A.4)
        return options.ground_clearance_m > 0 && y < road_top;         // on it
      });
      result.removed_ground = static_cast<int>(points.end() - ground_end);
      points.erase(ground_end, points.end());
    }
  }
  result.kept = static_cast<int>(points.size());
  return result;
}

}  // namespace raven::stopgo
