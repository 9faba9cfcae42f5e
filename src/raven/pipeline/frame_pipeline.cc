#include "raven/pipeline/frame_pipeline.h"

#include <stdexcept>

namespace raven {

const cv::Mat& FramePipeline::matched_left() const {
  static const cv::Mat kNone;
  return kNone;
}

void CheckPipelineInput(const std::string& who, const Rig& rig, const cv::Mat& left,
                        const cv::Mat& right) {
  if (left.type() != CV_8UC3 || right.type() != CV_8UC3)
    throw std::invalid_argument(who + ": images must be CV_8UC3");
  if (left.cols != rig.image_width || left.rows != rig.image_height || left.size() != right.size())
    throw std::invalid_argument(who + ": images are " + std::to_string(left.cols) + "x" +
                                std::to_string(left.rows) + ", the rig expects " +
                                std::to_string(rig.image_width) + "x" +
                                std::to_string(rig.image_height));
}

MatchedPair RectifyIfCalibrated(const StereoGeometry& geometry, const cv::Mat& left,
                                const cv::Mat& right, cv::Mat& left_rectified,
                                cv::Mat& right_rectified) {
  // Rectification only for the OpenCV path; the view-angle model works on
  // the raw images (3.7).
  if (!geometry.NeedsRectification()) return MatchedPair{&left, &right};
  geometry.Rectify(left, right, left_rectified, right_rectified);
  return MatchedPair{&left_rectified, &right_rectified};
}

}  // namespace raven
