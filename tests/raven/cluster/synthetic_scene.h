// Synthetic feature sets with known objects, for the clustering tests and
// bench/cluster_bench.cc: the outline and interior texture of targets
// (rectangles, discs, triangles: the shapes of the thesis's signs and
// vehicles) on an empty background, clutter patches (trees, a building's
// texture) and sparse noise, with the true boxes; and a score of zoom
// windows against them. Header-only, no test framework (the bench uses it).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <vector>

#include "raven/cluster/window_merge.h"
#include "raven/features/feature_set.h"

namespace raven::testing {

// A feature mask being drawn: CV_8UC1, 1 = feature.
class SyntheticFeatures {
 public:
  explicit SyntheticFeatures(cv::Size size) : mask_(size, CV_8UC1, cv::Scalar(0)) {}

  // One feature pixel (ignored outside the image).
  void Point(int x, int y) {
    if (x >= 0 && y >= 0 && x < mask_.cols && y < mask_.rows) mask_.at<uchar>(y, x) = 1;
  }
  // The 1-px border of r: what a contrast classifier finds on a target's
  // outline against a plain background.
  void Outline(const cv::Rect& r) {
    for (int x = r.x; x < r.x + r.width; ++x) Point(x, r.y), Point(x, r.y + r.height - 1);
    for (int y = r.y; y < r.y + r.height; ++y) Point(r.x, y), Point(r.x + r.width - 1, y);
  }
  // Every pixel of r.
  void Fill(const cv::Rect& r) {
    for (int y = r.y; y < r.y + r.height; ++y)
      for (int x = r.x; x < r.x + r.width; ++x) Point(x, y);
  }
  // Random features strictly inside r's border (its texture, lettering).
  void Texture(const cv::Rect& r, double density, std::mt19937& rng) {
    std::bernoulli_distribution on(std::clamp(density, 0.0, 1.0));
    for (int y = r.y + 1; y < r.y + r.height - 1; ++y)
      for (int x = r.x + 1; x < r.x + r.width - 1; ++x)
        if (on(rng)) Point(x, y);
  }
  // Outline + texture.
  void Target(const cv::Rect& r, double texture_density, std::mt19937& rng) {
    Outline(r);
    Texture(r, texture_density, rng);
  }
  // Random features anywhere in r (clutter), or over the whole image (noise).
  void Speckle(const cv::Rect& r, double density, std::mt19937& rng) {
    std::bernoulli_distribution on(std::clamp(density, 0.0, 1.0));
    const cv::Rect c = r & cv::Rect(0, 0, mask_.cols, mask_.rows);
    for (int y = c.y; y < c.y + c.height; ++y)
      for (int x = c.x; x < c.x + c.width; ++x)
        if (on(rng)) Point(x, y);
  }
  void Noise(double density, std::mt19937& rng) {
    Speckle(cv::Rect(0, 0, mask_.cols, mask_.rows), density, rng);
  }

  cv::Size size() const { return mask_.size(); }
  cv::Mat& mask() { return mask_; }

  // The FeatureSet a feature extractor would give: points row-major,
  // classes = 0 at features (any valid class), kNoFeature elsewhere.
  FeatureSet ToFeatureSet() const {
    FeatureSet set;
    set.classes.create(mask_.size(), CV_8UC1);
    set.classes.setTo(kNoFeature);
    for (int y = 0; y < mask_.rows; ++y)
      for (int x = 0; x < mask_.cols; ++x)
        if (mask_.at<uchar>(y, x)) {
          set.points.emplace_back(x, y);
          set.classes.at<uchar>(y, x) = 0;
        }
    return set;
  }

 private:
  cv::Mat mask_;
};

// A random scene. Lengths are for 160 px wide and scale with the width;
// densities per pixel are thinned by the scale (texture, clutter) or its
// square (noise) so that a feature band holds as much as at 160x120.
struct RandomSceneOptions {
  int min_targets = 2, max_targets = 6;
  int min_side_px = 4, max_side_px = 24;  // target sides at 160 px wide
  int spacing_px = 6;                     // free margin around each target
  double max_texture = 0.4;               // interior feature density
  int max_clutter_patches = 2;            // dense non-target patches
  double min_clutter = 0.05, max_clutter = 0.3;
  double max_noise = 0.015;  // background feature density
};

struct SyntheticScene {
  FeatureSet features;
  std::vector<cv::Rect> targets;  // true boxes
  std::vector<cv::Rect> clutter;  // patches that are not targets
};

inline SyntheticScene MakeRandomScene(cv::Size size, uint32_t seed,
                                      const RandomSceneOptions& o = {}) {
  std::mt19937 rng(seed);
  const double scale = size.width / 160.0;
  SyntheticFeatures s(size);
  SyntheticScene scene;
  std::uniform_int_distribution<int> count(o.min_targets, o.max_targets), shape(0, 2);
  const int min_side = std::max(2, static_cast<int>(o.min_side_px * scale));
  std::uniform_int_distribution<int> side(
      min_side, std::max(min_side, static_cast<int>(o.max_side_px * scale)));
  std::uniform_real_distribution<double> texture(0.0, o.max_texture), uniform(0.0, 1.0);
  const int margin = static_cast<int>(o.spacing_px * scale);
  const auto free_at = [&](const cv::Rect& r) {
    for (const cv::Rect& t : scene.targets)
      if ((cv::Rect(t.x - margin, t.y - margin, t.width + 2 * margin, t.height + 2 * margin) & r)
              .area() > 0)
        return false;
    return true;
  };
  const int wanted = count(rng);
  for (int tries = 0; static_cast<int>(scene.targets.size()) < wanted && tries < 200; ++tries) {
    const int w = std::min(side(rng), size.width), h = std::min(side(rng), size.height);
    std::uniform_int_distribution<int> x(0, size.width - w), y(0, size.height - h);
    cv::Rect box(x(rng), y(rng), w, h);
    const int kind = shape(rng);
    if (kind == 1) box.width = box.height = std::min(w, h) | 1;  // discs: odd diameter
    if (!free_at(box) || (box & cv::Rect(0, 0, size.width, size.height)) != box) continue;
    const double t = texture(rng) / scale;
    cv::Mat roi = s.mask()(box);
    if (kind == 0) {
      cv::rectangle(roi, cv::Rect(0, 0, box.width, box.height), 1, 1);
    } else if (kind == 1) {
      const int r = box.width / 2;
      cv::circle(roi, cv::Point(r, r), r, 1, 1);
    } else {  // a yield sign: apex down
      const std::vector<cv::Point> tri{
          {0, 0}, {box.width - 1, 0}, {(box.width - 1) / 2, box.height - 1}};
      cv::polylines(roi, tri, true, 1, 1);
    }
    // Texture strictly inside the outline.
    cv::Mat inside(box.size(), CV_8UC1, cv::Scalar(0));
    if (kind == 0)
      inside(cv::Rect(1, 1, std::max(0, box.width - 2), std::max(0, box.height - 2))).setTo(1);
    if (kind == 1)
      cv::circle(inside, cv::Point(box.width / 2, box.width / 2), std::max(0, box.width / 2 - 2), 1,
                 cv::FILLED);
    if (kind == 2) {
      const std::vector<cv::Point> tri{
          {2, 1}, {box.width - 3, 1}, {(box.width - 1) / 2, box.height - 3}};
      if (box.width > 5 && box.height > 4) cv::fillConvexPoly(inside, tri, 1);
    }
    for (int yy = 0; yy < box.height; ++yy)
      for (int xx = 0; xx < box.width; ++xx)
        if (inside.at<uchar>(yy, xx) && uniform(rng) < t) roi.at<uchar>(yy, xx) = 1;
    // The true box is the drawn outline's bounding box.
    cv::Mat points;
    cv::findNonZero(roi, points);
    const cv::Rect drawn = cv::boundingRect(points);
    scene.targets.push_back(drawn + box.tl());
  }
  std::uniform_int_distribution<int> patches(0, o.max_clutter_patches);
  std::uniform_real_distribution<double> clutter(o.min_clutter, o.max_clutter);
  for (int k = patches(rng); k > 0; --k) {
    const int w = std::min(2 * side(rng), size.width), h = std::min(2 * side(rng), size.height);
    std::uniform_int_distribution<int> x(0, size.width - w), y(0, size.height - h);
    const cv::Rect patch(x(rng), y(rng), w, h);
    if (!free_at(patch)) continue;
    s.Speckle(patch, clutter(rng) / scale, rng);
    scene.clutter.push_back(patch);
  }
  s.Noise(uniform(rng) * o.max_noise / (scale * scale), rng);
  scene.features = s.ToFeatureSet();
  return scene;
}

inline double IoU(const cv::Rect& a, const cv::Rect& b) {
  const double inter = (a & b).area();
  const double uni = a.area() + b.area() - inter;
  return uni > 0 ? inter / uni : 0.0;
}

// The largest distance between corresponding edges of two rects, pixels.
inline int EdgeDistancePx(const cv::Rect& a, const cv::Rect& b) {
  return std::max({std::abs(a.x - b.x), std::abs(a.y - b.y),
                   std::abs((a.x + a.width) - (b.x + b.width)),
                   std::abs((a.y + a.height) - (b.y + b.height))});
}

// How well windows find a scene's targets, summed over scenes.
struct ZoomScore {
  int targets = 0;
  int detected = 0;    // best window IoU >= 0.5
  int tight = 0;       // detected with every edge within tight_px
  double iou_sum = 0;  // best IoU per target
  int windows = 0;
  int false_windows = 0;  // windows with IoU < 0.1 against every target
  int scenes = 0;

  double detection_rate() const { return targets ? static_cast<double>(detected) / targets : 0; }
  double tight_rate() const { return targets ? static_cast<double>(tight) / targets : 0; }
  double mean_iou() const { return targets ? iou_sum / targets : 0; }
  double false_per_scene() const {
    return scenes ? static_cast<double>(false_windows) / scenes : 0;
  }
};

inline void Score(const std::vector<ZoomWindow>& windows, const SyntheticScene& scene, int tight_px,
                  ZoomScore& score) {
  ++score.scenes;
  score.windows += static_cast<int>(windows.size());
  for (const ZoomWindow& w : windows) {
    double best = 0;
    for (const cv::Rect& t : scene.targets) best = std::max(best, IoU(w.rect, t));
    score.false_windows += best < 0.1 ? 1 : 0;
  }
  for (const cv::Rect& t : scene.targets) {
    ++score.targets;
    double best = 0;
    cv::Rect best_rect;
    for (const ZoomWindow& w : windows)
      if (const double iou = IoU(w.rect, t); iou > best) best = iou, best_rect = w.rect;
    score.iou_sum += best;
    if (best >= 0.5) {
      ++score.detected;
      score.tight += EdgeDistancePx(best_rect, t) <= tight_px ? 1 : 0;
    }
  }
}

}  // namespace raven::testing
