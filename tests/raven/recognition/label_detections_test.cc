// LabelDetections and the LabellingPipeline decorator (`raven run --library`).
#include "raven/recognition/label_detections.h"

#include <stdexcept>

#include <gtest/gtest.h>

#include "raven/recognition/sign_views.h"

namespace raven::recognition {
namespace {

// A small library of the five signs at 10-15 m (8-12 px), built once.
const ObjectLibrary& SmallLibrary() {
  static const ObjectLibrary library = [] {
    SignViewSetOptions views;
    views.views_per_label = 24;
    views.min_distance_m = 9.0;
    views.max_distance_m = 14.0;
    return BuildLibrary(AsLabelledImages(RenderSignViewSet(views)));
  }();
  return library;
}

Detection DetectionAt(const cv::Rect& box) {
  Detection d;
  d.bbox = {static_cast<double>(box.x), static_cast<double>(box.y), static_cast<double>(box.width),
            static_cast<double>(box.height)};
  d.label = "stale";  // must be overwritten
  d.label_score = 0.5;
  return d;
}

TEST(LabelDetections, LabelsLibrarySignsAndClearsTheRest) {
  ObjectRecognizer recognizer(SmallLibrary());
  SignViewParams p;
  p.label = "stop";
  p.distance_m = 11.0;
  p.seed = 99;  // not a library view
  const SignView stop = RenderSignView(p);
  std::vector<Detection> detections = {DetectionAt(stop.box),
                                       DetectionAt(cv::Rect(-50, -50, 10, 10)),  // outside the image
                                       DetectionAt(cv::Rect(0, 0, 0, 0))};       // empty
  const LabelReport report = LabelDetections(recognizer, stop.image, detections);
  EXPECT_EQ(report.objects, 3);
  EXPECT_EQ(report.labelled, 1);
  EXPECT_EQ(report.empty_box, 2);
  ASSERT_TRUE(detections[0].label.has_value());
  EXPECT_EQ(*detections[0].label, "stop");
  EXPECT_GT(detections[0].label_score, 0.0);
  EXPECT_LE(detections[0].label_score, 1.0);
  for (int i : {1, 2}) {
    EXPECT_FALSE(detections[i].label.has_value()) << i;
    EXPECT_EQ(detections[i].label_score, 0.0) << i;
  }
}

TEST(LabelDetections, FractionalBoxesAreRoundedOutwards) {
  ObjectRecognizer recognizer(SmallLibrary());
  SignViewParams p;
  p.label = "yield";
  p.distance_m = 12.0;
  p.seed = 5;
  const SignView view = RenderSignView(p);
  Detection d = DetectionAt(view.box);
  d.bbox.x += 0.3;  // still covers the same pixels once rounded outwards
  d.bbox.w -= 0.6;
  std::vector<Detection> one = {d};
  LabelDetections(recognizer, view.image, one);
  std::vector<Detection> exact = {DetectionAt(view.box)};
  LabelDetections(recognizer, view.image, exact);
  EXPECT_EQ(one[0].label, exact[0].label);
  EXPECT_EQ(one[0].label_score, exact[0].label_score);
}

TEST(LabelDetections, RefusesAnImageOfAnotherType) {
  ObjectRecognizer recognizer(SmallLibrary());
  std::vector<Detection> none;
  EXPECT_THROW(LabelDetections(recognizer, cv::Mat(10, 10, CV_8UC1), none), std::invalid_argument);
  EXPECT_THROW(LabelDetections(recognizer, cv::Mat(), none), std::invalid_argument);
}

// A pipeline that "detects" one fixed box: the decorator must keep the
// detection and its fields, label it, and pass matched_right() through.
class OneBoxPipeline : public FramePipeline {
 public:
  explicit OneBoxPipeline(cv::Rect box) : box_(box) {}
  void Process(const cv::Mat&, const cv::Mat& right, PipelineFrameResult& result) override {
    right_ = right;
    result.detections.assign(1, DetectionAt(box_));
    result.detections[0].label.reset();
    result.detections[0].score = 0.75;
    result.detections[0].position_m = {1, 2, 3};
    result.timings.total_ms = 1.0;
  }
  const cv::Mat& matched_right() const override { return right_; }

 private:
  cv::Rect box_;
  cv::Mat right_;
};

TEST(LabellingPipeline, LabelsTheWrappedPipelinesDetections) {
  SignViewParams p;
  p.label = "do-not-enter";
  p.distance_m = 10.0;
  p.seed = 17;
  const SignView view = RenderSignView(p);
  OneBoxPipeline inner(view.box);
  LabellingPipeline labelling(inner, ObjectRecognizer(SmallLibrary()));
  PipelineFrameResult result;
  labelling.Process(view.image, view.image, result);
  ASSERT_EQ(result.detections.size(), 1u);
  const Detection& d = result.detections[0];
  ASSERT_TRUE(d.label.has_value());
  EXPECT_EQ(*d.label, "do-not-enter");
  EXPECT_EQ(d.score, 0.75);
  EXPECT_EQ(d.position_m[2], 3.0);
  EXPECT_GE(result.timings.total_ms, 1.0);
  EXPECT_EQ(labelling.last_report().labelled, 1);
  EXPECT_EQ(labelling.total_labelled(), 1);
  EXPECT_EQ(labelling.matched_right().data, view.image.data);
}

}  // namespace
}  // namespace raven::recognition
