// A synthetic stereo pair for the window tests of match/: a textured box at
// one disparity in front of a textured background at a smaller one, and a
// flat stripe with no texture. The left image sees each surface shifted
// right by its disparity (left x = right x + d), the box hiding what lies
// behind it.
#pragma once

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace raven::testing {

struct BoxScene {
  cv::Mat left, right;
};

inline BoxScene MakeBoxScene(const cv::Rect& box, double box_disparity, double background_disparity,
                             const cv::Rect& flat, const cv::Scalar& flat_colour, uint64_t seed,
                             int width = 160, int height = 120) {
  BoxScene s;
  s.right.create(height, width, CV_8UC3);
  cv::RNG rng(seed);
  rng.fill(s.right, cv::RNG::UNIFORM, 20, 236);
  cv::GaussianBlur(s.right, s.right, cv::Size(0, 0), 1.0);
  s.right(flat).setTo(flat_colour);
  cv::Mat map_x(height, width, CV_32F), map_y(height, width, CV_32F);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const bool on_box = y >= box.y && y < box.y + box.height && x - box_disparity >= box.x &&
                          x - box_disparity < box.x + box.width;
      map_x.at<float>(y, x) = static_cast<float>(x - (on_box ? box_disparity : background_disparity));
      map_y.at<float>(y, x) = static_cast<float>(y);
    }
  cv::remap(s.right, s.left, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_REFLECT);
  return s;
}

}  // namespace raven::testing
