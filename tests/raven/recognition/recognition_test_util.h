// Small synthetic objects with known answers for the recognition tests:
// three shapes that differ in colour and layout, drawn at any size with a
// little noise, so that a library of a few views per label is quick to build
// and its answers are clear-cut.
#pragma once

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "raven/recognition/object_library.h"

namespace raven::recognition::testing {

inline const std::vector<std::string>& ShapeLabels() {
  static const std::vector<std::string> labels = {"bar", "checker", "disc"};
  return labels;
}

// label: "bar" (white horizontal bar on blue), "checker" (black and yellow
// 2x2 checker), "disc" (red disc on grey), "flat" (uniform grey: in no
// library). size_px square, Gaussian noise sigma 2 levels from seed.
inline cv::Mat DrawShape(const std::string& label, int size_px, uint32_t seed) {
  cv::Mat image(size_px, size_px, CV_8UC3, cv::Scalar(128, 128, 128));
  const int s = size_px;
  if (label == "bar") {
    image.setTo(cv::Scalar(160, 60, 20));
    cv::rectangle(image, cv::Rect(s / 8, 3 * s / 8, s - s / 4, s / 4), cv::Scalar(240, 240, 240), cv::FILLED);
  } else if (label == "checker") {
    image.setTo(cv::Scalar(20, 200, 240));
    cv::rectangle(image, cv::Rect(0, 0, s / 2, s / 2), cv::Scalar(20, 20, 20), cv::FILLED);
    cv::rectangle(image, cv::Rect(s / 2, s / 2, s - s / 2, s - s / 2), cv::Scalar(20, 20, 20), cv::FILLED);
  } else if (label == "disc") {
    cv::circle(image, {s / 2, s / 2}, s / 2 - 1, cv::Scalar(40, 40, 200), cv::FILLED, cv::LINE_AA);
  }
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 2.0);
  for (int y = 0; y < s; ++y)
    for (int x = 0; x < 3 * s; ++x) {
      uint8_t& v = image.ptr<uint8_t>(y)[x];
      v = cv::saturate_cast<uint8_t>(v + noise(rng));
    }
  return image;
}

// views_per_label views of each shape at sizes 8 .. 8 + 2 (views - 1) px.
inline std::vector<LabelledImage> ShapeViews(int views_per_label) {
  std::vector<LabelledImage> images;
  uint32_t seed = 1;
  for (const std::string& label : ShapeLabels())
    for (int i = 0; i < views_per_label; ++i) {
      LabelledImage im;
      im.label = label;
      im.image = DrawShape(label, 8 + 2 * i, seed++);
      im.source = label + "/" + std::to_string(i) + ".png";
      images.push_back(im);
    }
  return images;
}

}  // namespace raven::recognition::testing
