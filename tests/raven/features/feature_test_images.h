// Synthetic test images for the contrast feature tests: seeded, so every
// test run sees the same pixels.
#pragma once

#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace raven::test {

enum class ImageKind { kRandom, kSmooth, kRealistic };

inline std::string ImageKindName(ImageKind kind) {
  switch (kind) {
    case ImageKind::kRandom: return "Random";
    case ImageKind::kSmooth: return "Smooth";
    case ImageKind::kRealistic: return "Realistic";
  }
  return "Unknown";
}

// Uniform random 8-bit channels: contrast everywhere, every class occurs.
inline cv::Mat RandomImage(cv::Size size, uint64_t seed) {
  cv::Mat image(size, CV_8UC3);
  cv::RNG rng(seed);
  rng.fill(image, cv::RNG::UNIFORM, 0, 256);
  return image;
}

// Blurred random texture: neighbour differences of a few levels, so that
// many pixels sit right at the thresholds.
inline cv::Mat SmoothImage(cv::Size size, uint64_t seed) {
  cv::Mat image = RandomImage(size, seed);
  if (size.width >= 2 && size.height >= 2) cv::GaussianBlur(image, image, cv::Size(0, 0), 1.5);
  return image;
}

// Where RealisticImage draws its "trees".
inline std::vector<cv::Rect> RealisticTreeRegions(cv::Size size) {
  std::vector<cv::Rect> trees;
  for (int t = 0; t < 3; ++t)
    trees.emplace_back(size.width * (1 + 3 * t) / 10, size.height / 6, size.width / 8, size.height / 3);
  return trees;
}

// A road-scene-like image: a smooth low-contrast background, a gray "road"
// band, a fine high-contrast "tree" texture, solid colour "signs" on
// vertical "poles", and Gaussian sensor noise of 3 levels per channel.
inline cv::Mat RealisticImage(cv::Size size, uint64_t seed) {
  cv::RNG rng(seed);
  cv::Mat texture(size, CV_32FC3);
  rng.fill(texture, cv::RNG::UNIFORM, 0.0, 1.0);
  const double scale = std::max(1.0, size.width / 160.0);
  cv::GaussianBlur(texture, texture, cv::Size(0, 0), 2.5 * scale);
  cv::Mat image;
  // Blurring uniform noise leaves a tight distribution around 0.5: stretch.
  texture.convertTo(image, CV_8UC3, 400.0, 120.0 - 200.0);
  const int w = size.width, h = size.height;
  const auto s = [&](double v) { return static_cast<int>(v * scale); };
  // Road: lower third, gray.
  cv::rectangle(image, cv::Rect(0, 2 * h / 3, w, h - 2 * h / 3), cv::Scalar(95, 96, 98), cv::FILLED);
  // Trees: foliage finer than a pixel, i.e. independent random green
  // levels per pixel (what distant trees look like at 160 x 120).
  for (const cv::Rect& tree : RealisticTreeRegions(size)) {
    for (int y = tree.y; y < tree.y + tree.height && y < h; ++y)
      for (int x = tree.x; x < tree.x + tree.width && x < w; ++x) {
        const int v = rng.uniform(30, 100);
        image.at<cv::Vec3b>(y, x) = cv::Vec3b(static_cast<uint8_t>(v / 3), static_cast<uint8_t>(v),
                                              static_cast<uint8_t>(v / 2));
      }
  }
  // Poles and signs.
  for (int k = 0; k < 3; ++k) {
    const int x = w * (2 + 3 * k) / 10 + s(4);
    cv::rectangle(image, cv::Rect(x, h / 3, std::max(1, s(2)), h / 2), cv::Scalar(60, 70, 80), cv::FILLED);
    cv::rectangle(image, cv::Rect(x - s(5), h / 4, s(12), s(10)),
                  k == 0 ? cv::Scalar(40, 40, 200) : k == 1 ? cv::Scalar(30, 200, 220) : cv::Scalar(230, 230, 230),
                  cv::FILLED);
  }
  cv::Mat noise(size, CV_16SC3);
  rng.fill(noise, cv::RNG::NORMAL, 0.0, 3.0);
  cv::Mat noisy;
  cv::add(image, noise, noisy, cv::noArray(), CV_8UC3);
  return noisy;
}

inline cv::Mat MakeImage(ImageKind kind, cv::Size size, uint64_t seed) {
  switch (kind) {
    case ImageKind::kRandom: return RandomImage(size, seed);
    case ImageKind::kSmooth: return SmoothImage(size, seed);
    case ImageKind::kRealistic: return RealisticImage(size, seed);
  }
  return {};
}

// An image of one gray level with given pixels set (x, y, level).
inline cv::Mat GrayPattern(cv::Size size, int background) {
  return cv::Mat(size, CV_8UC3, cv::Scalar(background, background, background));
}
inline void SetGray(cv::Mat& image, int x, int y, int level) {
  const auto v = static_cast<uint8_t>(level);
  image.at<cv::Vec3b>(y, x) = cv::Vec3b(v, v, v);
}

}  // namespace raven::test
