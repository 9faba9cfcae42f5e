#include "raven/live/calibration_view.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

namespace raven::live {

CalibrationReadout MakeCalibrationReadout(const RegistrationEstimate& estimate, int width_px) {
  CalibrationReadout r;
  r.valid = estimate.valid();
  r.shift_px = estimate.shift_px;
  r.roll_deg = estimate.roll_deg;
  r.confidence = estimate.confidence;
  r.residual_px = estimate.residual_px;
  // CONTRACT: left row = r + shift + tan(roll) (c - (W-1)/2); the worst
  // column is an outer one.
  r.row_error_px = std::abs(estimate.shift_px) +
                   std::abs(std::tan(estimate.roll_deg * CV_PI / 180.0)) * (width_px - 1) / 2.0;
  return r;
}

std::string CalibrationViewOptions::Check() const {
  if (min_image_width_px < 1 || min_image_width_px > 8192)
    return "min_image_width_px: must be in [1, 8192]";
  if (!(cross_fraction > 0 && cross_fraction <= 0.5)) return "cross_fraction: must be in (0, 0.5]";
  if (guide_lines < 0 || guide_lines > 64) return "guide_lines: must be in [0, 64]";
  return {};
}

void DrawCalibrationView(const cv::Mat& left, const cv::Mat& right,
                         const CalibrationReadout& readout, const CalibrationViewOptions& options,
                         cv::Mat& out) {
  if (const std::string e = options.Check(); !e.empty())
    throw std::invalid_argument("DrawCalibrationView: " + e);
  if (left.empty() || left.type() != CV_8UC3 || right.type() != CV_8UC3 || left.size() != right.size())
    throw std::invalid_argument("DrawCalibrationView: left and right must be CV_8UC3 of one size");
  const int scale = std::max(1, (options.min_image_width_px + left.cols - 1) / left.cols);
  const cv::Size scaled(left.cols * scale, left.rows * scale);
  const int gap = 8, strip_h = 48;
  out.create(scaled.height + strip_h, 2 * scaled.width + gap, CV_8UC3);
  out.setTo(cv::Scalar(0, 0, 0));
  const cv::Rect rects[2] = {cv::Rect(0, 0, scaled.width, scaled.height),
                             cv::Rect(scaled.width + gap, 0, scaled.width, scaled.height)};
  const cv::Mat* images[2] = {&left, &right};
  for (int i = 0; i < 2; ++i) {
    cv::Mat dst = out(rects[i]);
    cv::resize(*images[i], dst, scaled, 0, 0, cv::INTER_NEAREST);
    for (int g = 1; g <= options.guide_lines; ++g) {
      const int y = scaled.height * g / (options.guide_lines + 1);
      cv::line(dst, cv::Point(0, y), cv::Point(scaled.width - 1, y), cv::Scalar(0, 200, 255), 1);
    }
    // The cross-hairs over the image centre (4.5): the centre of pixel
    // ((W-1)/2, (H-1)/2) of the original image, 2 px thick.
    const cv::Point c(static_cast<int>(std::lround(((left.cols - 1) / 2.0 + 0.5) * scale - 0.5)),
                      static_cast<int>(std::lround(((left.rows - 1) / 2.0 + 0.5) * scale - 0.5)));
    const int arm = std::max(4, static_cast<int>(scaled.height * options.cross_fraction));
    cv::line(dst, c - cv::Point(arm, 0), c + cv::Point(arm, 0), kCrossHairColour, 2);
    cv::line(dst, c - cv::Point(0, arm), c + cv::Point(0, arm), kCrossHairColour, 2);
    cv::putText(dst, i == 0 ? "LEFT" : "RIGHT", cv::Point(6, 18), cv::FONT_HERSHEY_SIMPLEX, 0.5,
                cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
  }
  char line[200];
  if (readout.valid) {
    std::snprintf(line, sizeof line,
                  "shift %+.2f px   roll %+.3f deg   row error %.2f px   confidence %.2f   "
                  "residual %.2f px",
                  readout.shift_px, readout.roll_deg, readout.row_error_px, readout.confidence,
                  readout.residual_px);
  } else {
    std::snprintf(line, sizeof line, "registration: no usable estimate (too little texture?)");
  }
  const cv::Scalar colour = !readout.valid ? cv::Scalar(0, 165, 255)
                            : readout.row_error_px < 0.5 ? cv::Scalar(60, 220, 60)
                                                         : cv::Scalar(0, 230, 255);
  cv::putText(out, line, cv::Point(8, scaled.height + 20), cv::FONT_HERSHEY_SIMPLEX, 0.5, colour, 1,
              cv::LINE_AA);
  cv::putText(out, "align the red cross-hairs with the target; drive row error to 0",
              cv::Point(8, scaled.height + 40), cv::FONT_HERSHEY_SIMPLEX, 0.45,
              cv::Scalar(200, 200, 200), 1, cv::LINE_AA);
}

}  // namespace raven::live
