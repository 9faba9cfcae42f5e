// Stereo pairs with exactly known disparities for the dense matcher's tests:
// a band-limited random texture T(u, v) sampled at continuous coordinates,
// so that a right image at subpixel disparity is exact, not interpolated.
// Left-reference convention (CONTRACT): left pixel x shows what right pixel
// x - d shows, i.e. R(xr, y) = L-surface at u = xr + d.
#pragma once

#include <cmath>
#include <random>
#include <vector>

#include <opencv2/core.hpp>

namespace raven::dense::testing {

// A sum of random sinusoids (periods 3..40 px) plus a random offset: smooth
// enough to sample anywhere, textured enough for census to match.
class Texture {
 public:
  explicit Texture(unsigned seed, int terms = 24) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> period(3.0, 40.0), angle(0, 2 * M_PI), phase(0, 2 * M_PI),
        amp(10.0, 25.0);
    for (int i = 0; i < terms; ++i) {
      const double p = period(rng), a = angle(rng);
      waves_.push_back({2 * M_PI / p * std::cos(a), 2 * M_PI / p * std::sin(a), phase(rng), amp(rng)});
    }
    offset_ = std::uniform_real_distribution<double>(90, 160)(rng);
  }
  double operator()(double u, double v) const {
    double s = offset_;
    for (const Wave& w : waves_) s += w.amp * std::sin(w.ku * u + w.kv * v + w.phase) / std::sqrt(waves_.size() / 4.0);
    return s;
  }

 private:
  struct Wave {
    double ku, kv, phase, amp;
  };
  std::vector<Wave> waves_;
  double offset_ = 128;
};

struct SyntheticPair {
  cv::Mat left, right;  // CV_8UC1
  cv::Mat truth;        // CV_32FC1 left-reference disparity
  cv::Mat occluded;     // CV_8UC1, 255 where the left pixel is hidden from the right camera
};

// A background plane at disparity d_bg with a foreground rectangle (left
// image coordinates) at d_fg > d_bg in front of it; fg empty: background only.
inline SyntheticPair MakePlanes(int width, int height, double d_bg, double d_fg, cv::Rect fg, unsigned seed) {
  const Texture bg(seed), front(seed + 1000);
  SyntheticPair p;
  p.left.create(height, width, CV_8UC1);
  p.right.create(height, width, CV_8UC1);
  p.truth.create(height, width, CV_32FC1);
  p.occluded = cv::Mat::zeros(height, width, CV_8UC1);
  const auto in_fg = [&](double u, int y) { return y >= fg.y && y < fg.y + fg.height && u >= fg.x && u < fg.x + fg.width; };
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const bool f = in_fg(x, y);
      p.left.at<uint8_t>(y, x) = cv::saturate_cast<uint8_t>(f ? front(x, y) : bg(x, y));
      p.truth.at<float>(y, x) = static_cast<float>(f ? d_fg : d_bg);
      // Right pixel xr sees the foreground where xr + d_fg falls on it.
      const double u_fg = x + d_fg;
      p.right.at<uint8_t>(y, x) =
          cv::saturate_cast<uint8_t>(in_fg(u_fg, y) ? front(u_fg, y) : bg(x + d_bg, y));
      // A background left pixel whose right pixel shows the foreground.
      if (!f && in_fg(x - d_bg + d_fg, y)) p.occluded.at<uint8_t>(y, x) = 255;
    }
  return p;
}

}  // namespace raven::dense::testing
