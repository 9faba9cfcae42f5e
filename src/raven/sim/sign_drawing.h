// Road-sign faces drawn by the project with OpenCV drawing calls: the five
// signs of the thesis's object library (4.6: crosswalk, do-not-enter,
// merge-left, stop, yield) and four distractors that are NOT in the library
// (speed-limit, one-way, no-parking, school), used later to test that
// recognition rejects what it does not know.
//
// The drawings are the simulator's sign textures and also the source of the
// recognition library, so they are clean, high-contrast and mutually
// distinct, after the US MUTCD designs.
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace raven::sim {

// The five library labels, in the thesis's (alphabetical) order.
std::vector<std::string> LibrarySignLabels();
// The four distractor labels.
std::vector<std::string> DistractorSignLabels();

// Physical dimensions of a sign.
struct SignSize {
  double nominal_m = 0;  // MUTCD designation: across flats (stop), side (yield, diamonds), ...
  double width_m = 0;    // horizontal extent of the sign's shape, metres
  double height_m = 0;   // vertical extent of the sign's shape, metres
};

// Throws std::invalid_argument on an unknown label. Library signs: stop
// 0.75 (30 in), yield 0.9 side, do-not-enter 0.75 disc, merge-left and
// crosswalk 0.75 side (diamonds, 1.06 m corner to corner).
SignSize SignDimensions(const std::string& label);

// The sign face as a size_px x size_px CV_8UC4 BGRA image with alpha 0
// outside the shape (255 inside, anti-aliased edge). The square maps to
// max(width_m, height_m) of the sign; the shape is centred and touches the
// square's edges along its larger extent. Throws std::invalid_argument on an
// unknown label or size_px < 16.
cv::Mat DrawSign(const std::string& label, int size_px);

}  // namespace raven::sim
