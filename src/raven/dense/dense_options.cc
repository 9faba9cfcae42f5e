#include "raven/dense/dense_options.h"

#include <cmath>
#include <stdexcept>

#include "raven/dense/sgm.h"

namespace raven::dense {

const char* SubpixelName(Subpixel s) {
  switch (s) {
    case Subpixel::kNone: return "none";
    case Subpixel::kParabola: return "parabola";
    case Subpixel::kEquiangular: return "equiangular";
  }
  return "?";
}

const char* HoleFillName(HoleFill h) {
  switch (h) {
    case HoleFill::kNone: return "none";
    case HoleFill::kBackground: return "background";
  }
  return "?";
}

Subpixel ParseSubpixel(const std::string& name) {
  for (Subpixel s : {Subpixel::kNone, Subpixel::kParabola, Subpixel::kEquiangular})
    if (name == SubpixelName(s)) return s;
  throw std::invalid_argument("subpixel must be none, parabola or equiangular, got '" + name + "'");
}

HoleFill ParseHoleFill(const std::string& name) {
  for (HoleFill h : {HoleFill::kNone, HoleFill::kBackground})
    if (name == HoleFillName(h)) return h;
  throw std::invalid_argument("hole fill must be none or background, got '" + name + "'");
}

std::string DenseOptions::Check() const {
  // Disparities travel as 16-bit fixed point with 4 fraction bits
  // (cv::filterSpeckles), so |d| * 16 must fit in int16.
  constexpr int kLimit = 2000;
  if (min_disparity < -kLimit || min_disparity > kLimit)
    return "min_disparity must be in [-2000, 2000], got " + std::to_string(min_disparity);
  if (max_disparity < min_disparity || max_disparity > kLimit)
    return "max_disparity must be in [min_disparity, 2000], got " + std::to_string(max_disparity);
  if (census_width < 1 || census_height < 1 || census_width % 2 == 0 || census_height % 2 == 0)
    return "census window must have odd positive sides, got " + std::to_string(census_width) + "x" +
           std::to_string(census_height);
  if (census_width * census_height - 1 > 64 || census_width * census_height < 2)
    return "census window " + std::to_string(census_width) + "x" + std::to_string(census_height) +
           " must have 2..65 pixels (a 64-bit code)";
  if (p1 < 0 || p1 > kMaxP2) return "p1 must be in [0, " + std::to_string(kMaxP2) + "], got " + std::to_string(p1);
  if (p2 < p1 || p2 > kMaxP2)
    return "p2 must be in [p1, " + std::to_string(kMaxP2) + "], got " + std::to_string(p2);
  if (p2_gradient_scale < 0 || p2_gradient_scale > 255)
    return "p2_gradient_scale must be in [0, 255], got " + std::to_string(p2_gradient_scale);
  if (paths != 4 && paths != 8) return "paths must be 4 or 8, got " + std::to_string(paths);
  if (band_paths != 2 && band_paths != 4 && band_paths != 8)
    return "band_paths must be 2, 4 or 8, got " + std::to_string(band_paths);
  if (uniqueness_percent < 0 || uniqueness_percent > 99)
    return "uniqueness_percent must be in [0, 99], got " + std::to_string(uniqueness_percent);
  if (lr_tolerance_px < -1) return "lr_tolerance_px must be >= 0, or -1 for off; got " + std::to_string(lr_tolerance_px);
  if (speckle_size_px < 0) return "speckle_size_px must be >= 0, got " + std::to_string(speckle_size_px);
  if (!(speckle_range_px >= 0) || speckle_range_px > 100)
    return "speckle_range_px must be in [0, 100], got " + std::to_string(speckle_range_px);
  if (pyramid_levels < -1 || pyramid_levels > 6)
    return "pyramid_levels must be in [0, 6], or -1 for automatic; got " + std::to_string(pyramid_levels);
  if (band_px < kSgmLanes || band_px % kSgmLanes != 0 || band_px > 256)
    return "band_px must be a multiple of 16 in [16, 256], got " + std::to_string(band_px);
  if (threads < 1 || threads > 256) return "threads must be in [1, 256], got " + std::to_string(threads);
  return {};
}

}  // namespace raven::dense
