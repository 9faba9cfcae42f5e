#include "raven/recognition/label_detections.h"

#include <chrono>
#include <cmath>
#include <stdexcept>
#include <utility>

namespace raven::recognition {

LabelReport LabelDetections(ObjectRecognizer& recognizer, const cv::Mat& right_bgr,
                            std::vector<Detection>& detections) {
  if (right_bgr.empty() || right_bgr.type() != CV_8UC3)
    throw std::invalid_argument("LabelDetections: right image must be non-empty CV_8UC3 (BGR)");
  LabelReport report;
  Recognition r;
  for (Detection& d : detections) {
    ++report.objects;
    d.label.reset();
    d.label_score = 0;
    if (!(d.bbox.w > 0 && d.bbox.h > 0) || !std::isfinite(d.bbox.x) || !std::isfinite(d.bbox.y)) {
      ++report.empty_box;
      continue;
    }
    // Outwards to whole pixels: the box covers every pixel the detection
    // touches (a window from subpixel depth mapping may be fractional).
    const int x0 = static_cast<int>(std::floor(d.bbox.x)), y0 = static_cast<int>(std::floor(d.bbox.y));
    const int x1 = static_cast<int>(std::ceil(d.bbox.x + d.bbox.w));
    const int y1 = static_cast<int>(std::ceil(d.bbox.y + d.bbox.h));
    recognizer.Recognize(right_bgr, cv::Rect(x0, y0, x1 - x0, y1 - y0), r);
    if (r.status == RecognitionStatus::kEmptyBox) {
      ++report.empty_box;
      continue;
    }
    if (r.status == RecognitionStatus::kMatched) {
      // std::string assign reuses the optional's buffer when it had one.
      d.label.emplace(r.label);
      d.label_score = r.score;
      ++report.labelled;
    }
  }
  return report;
}

LabellingPipeline::LabellingPipeline(FramePipeline& inner, ObjectRecognizer recognizer)
    : inner_(inner), recognizer_(std::move(recognizer)) {}

void LabellingPipeline::Process(const cv::Mat& left, const cv::Mat& right, PipelineFrameResult& result) {
  inner_.Process(left, right, result);
  const auto start = std::chrono::steady_clock::now();
  last_ = LabelDetections(recognizer_, inner_.matched_right(), result.detections);
  total_labelled_ += last_.labelled;
  // Labelling is part of getting the frame's objects: it counts in the
  // total the runner reports as latency.
  result.timings.total_ms +=
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace raven::recognition
