// Calibration mode (thesis 4.5): "stereocapture is performed with red cross
// hairs drawn over the center of the image. The cameras are oriented about
// their ball joints until the red and black cross hairs line up." Both live
// images side by side, each with the red cross-hairs over its centre, plus
// what the thesis lacked: the live registration estimate (3.4's vertical
// shift and roll, CONTRACT `register` convention) and the row-alignment
// error it implies, as numbers, while the cameras are adjusted; and
// horizontal guide lines across both images so that row misalignment can be
// seen.
#pragma once

#include <string>

#include <opencv2/core.hpp>

#include "raven/preprocess/registration.h"

namespace raven::live {

struct CalibrationReadout {
  bool valid = false;       // the estimate is usable (confidence > 0)
  double shift_px = 0;      // left row - right row at the centre column
  double roll_deg = 0;      // CONTRACT register roll
  double confidence = 0;    // [0, 1]
  // Largest row misalignment over the image width implied by shift and roll:
  // |shift| + |tan(roll)| (W-1)/2, pixels. What the adjustment drives to 0
  // (under 0.5 px rows match to the pixel).
  double row_error_px = 0;
  double residual_px = 0;   // rms distance of the strip shifts from the fitted line
};

// The readout of one estimate for images `width_px` wide.
CalibrationReadout MakeCalibrationReadout(const RegistrationEstimate& estimate, int width_px);

struct CalibrationViewOptions {
  // Each image is scaled by the smallest integer factor making it at least
  // this wide (nearest-neighbour), pixels; 480 puts two 160x120 thesis frames
  // side by side in under 1000 px.
  int min_image_width_px = 480;
  // Cross-hair arm length as a fraction of the image height (each side):
  // 0.25 crosses the middle half like the thesis's taped cross.
  double cross_fraction = 0.25;
  // Horizontal guide lines drawn across both images, evenly spaced; 0: none.
  int guide_lines = 4;
  std::string Check() const;
};

// The red cross-hair colour (BGR), so that tests can look for it.
inline const cv::Scalar kCrossHairColour(0, 0, 255);

// left, right: raw CV_8UC3 of the same size. out: [left | right] scaled,
// red cross-hairs over each centre, guide lines, and a text strip below with
// the readout. Throws std::invalid_argument for bad images or options.
void DrawCalibrationView(const cv::Mat& left, const cv::Mat& right,
                         const CalibrationReadout& readout, const CalibrationViewOptions& options,
                         cv::Mat& out);

}  // namespace raven::live
