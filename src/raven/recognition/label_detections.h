// Labelling the pipeline's detections with the object library (thesis 3.8
// in the realtime loop, which the thesis never did): each detection's box
// in the right image the pipeline matched in is recognised
// (object_recognizer.h) and its CONTRACT `label` / `label_score` set.
//
// The thesis recognised objects from the windows histogram zooming found
// (3.5 -> 3.8): the detection's bbox is exactly that window after
// correspondence and depth mapping, in the reference (right) image.
#pragma once

#include <memory>
#include <vector>

#include <opencv2/core.hpp>

#include "raven/io/records.h"
#include "raven/pipeline/frame_pipeline.h"
#include "raven/recognition/object_recognizer.h"

namespace raven::recognition {

// What LabelDetections did to one frame's detections.
struct LabelReport {
  int objects = 0;   // detections looked at
  int labelled = 0;  // given a library label
  int empty_box = 0; // box outside the image (left unlabelled)
};

// Sets label and label_score of every detection from recognizer's decision
// on its bbox in right_bgr (CV_8UC3, the image the boxes are in; throws
// std::invalid_argument otherwise). Boxes are rounded outwards to whole
// pixels and clipped to the image; a detection that gets no label has
// label = nullopt and label_score = 0 (CONTRACT: `null` when not
// recognised). Allocates nothing once the recognizer is warm.
LabelReport LabelDetections(ObjectRecognizer& recognizer, const cv::Mat& right_bgr,
                            std::vector<Detection>& detections);
// The same for a whole CONTRACT frame record.
inline LabelReport LabelDetections(ObjectRecognizer& recognizer, const cv::Mat& right_bgr,
                                   DetectionFrame& frame) {
  return LabelDetections(recognizer, right_bgr, frame.objects);
}

// A FramePipeline decorator (`raven run --library LIB`): runs the wrapped
// pipeline and labels its detections in its matched_right() image, so the
// runner, the JSON-lines writer and the video need no change. The time
// spent labelling is counted in the frame's total (latency: the objects
// are known once labelled). The wrapped pipeline must outlive this one.
class LabellingPipeline final : public FramePipeline {
 public:
  LabellingPipeline(FramePipeline& inner, ObjectRecognizer recognizer);
  void Process(const cv::Mat& left, const cv::Mat& right, PipelineFrameResult& result) override;
  const cv::Mat& matched_right() const override { return inner_.matched_right(); }
  const cv::Mat& matched_left() const override { return inner_.matched_left(); }
  // The last frame's labelling, and totals over all frames.
  const LabelReport& last_report() const { return last_; }
  int64_t total_labelled() const { return total_labelled_; }

 private:
  FramePipeline& inner_;
  ObjectRecognizer recognizer_;
  LabelReport last_;
  int64_t total_labelled_ = 0;
};

}  // namespace raven::recognition
