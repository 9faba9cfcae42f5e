#include "raven/view/annotate.h"

#include <algorithm>
#include <cstdio>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

namespace raven {

int AnnotationScale(int width_px, const AnnotateOptions& options) {
  if (width_px <= 0) return 1;
  return std::max(1, (options.min_output_width_px + width_px - 1) / width_px);
}

void AnnotateObjects(const cv::Mat& right, const std::vector<Detection>& objects,
                     const AnnotateOptions& options, cv::Mat& out,
                     const std::vector<TruthObject>* truth) {
  if (right.type() != CV_8UC3 || right.empty())
    throw std::invalid_argument("AnnotateObjects: image must be a non-empty CV_8UC3");
  const int scale = AnnotationScale(right.cols, options);
  cv::resize(right, out, cv::Size(right.cols * scale, right.rows * scale), 0, 0, cv::INTER_NEAREST);
  const double font = 0.4 + 0.1 * std::min(scale, 4);
  auto to_rect = [scale](const BoxPx& b) {
    return cv::Rect(static_cast<int>(b.x * scale), static_cast<int>(b.y * scale),
                    std::max(1, static_cast<int>(b.w * scale)), std::max(1, static_cast<int>(b.h * scale)));
  };
  if (truth) {
    for (const TruthObject& t : *truth) cv::rectangle(out, to_rect(t.bbox), cv::Scalar(160, 160, 160), 1);
  }
  char text[96];
  for (const Detection& d : objects) {
    const cv::Rect r = to_rect(d.bbox);
    const cv::Scalar colour = d.label ? cv::Scalar(60, 220, 60) : cv::Scalar(0, 230, 255);
    cv::rectangle(out, r, colour, 2);
    std::string top;
    if (d.label) top = *d.label + " ";
    if (options.draw_range) {
      std::snprintf(text, sizeof text, "%.1f m", d.position_m[2]);
      top += text;
    }
    if (!top.empty()) {
      cv::putText(out, top, cv::Point(r.x, std::max(12, r.y - 4)), cv::FONT_HERSHEY_SIMPLEX, font,
                  cv::Scalar(0, 0, 0), 3, cv::LINE_AA);
      cv::putText(out, top, cv::Point(r.x, std::max(12, r.y - 4)), cv::FONT_HERSHEY_SIMPLEX, font,
                  colour, 1, cv::LINE_AA);
    }
    if (options.draw_size) {
      std::snprintf(text, sizeof text, "%.2f x %.2f m", d.size_m[0], d.size_m[1]);
      cv::putText(out, text, cv::Point(r.x, r.y + r.height + 14), cv::FONT_HERSHEY_SIMPLEX, font,
                  colour, 1, cv::LINE_AA);
    }
  }
  if (!options.caption.empty()) {
    const cv::Point at(6, out.rows - 8);
    cv::putText(out, options.caption, at, cv::FONT_HERSHEY_SIMPLEX, font, cv::Scalar(0, 0, 0), 3,
                cv::LINE_AA);
    cv::putText(out, options.caption, at, cv::FONT_HERSHEY_SIMPLEX, font, cv::Scalar(255, 255, 255),
                1, cv::LINE_AA);
  }
}

}  // namespace raven
