#include "raven/dense/dense_metrics.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "raven/dense/pfm.h"
#include "raven/source/image_file.h"

namespace raven::dense {

DisparityErrorStats EvaluateDisparity(const cv::Mat& estimate, const cv::Mat& truth, double threshold_px) {
  if (estimate.type() != CV_32FC1 || truth.type() != CV_32FC1)
    throw std::invalid_argument("EvaluateDisparity: estimate and truth must be CV_32FC1");
  if (estimate.size() != truth.size())
    throw std::invalid_argument("EvaluateDisparity: estimate is " + std::to_string(estimate.cols) + "x" +
                                std::to_string(estimate.rows) + ", truth " + std::to_string(truth.cols) + "x" +
                                std::to_string(truth.rows));
  DisparityErrorStats s;
  s.threshold_px = threshold_px;
  for (int y = 0; y < truth.rows; ++y) {
    const float* t = truth.ptr<float>(y);
    const float* e = estimate.ptr<float>(y);
    for (int x = 0; x < truth.cols; ++x) {
      if (!std::isfinite(t[x]) || t[x] <= 0) continue;
      ++s.known;
      if (!std::isfinite(e[x])) {
        ++s.bad;
        ++s.d1_bad;
        continue;
      }
      ++s.estimated;
      const double err = std::abs(static_cast<double>(e[x]) - t[x]);
      s.sum_abs_error_px += err;
      if (err > threshold_px) ++s.bad;
      if (err > 3.0 && err > 0.05 * t[x]) ++s.d1_bad;
    }
  }
  return s;
}

cv::Mat ReadDisparityTruth(const std::filesystem::path& path, double truth_scale) {
  if (!(truth_scale > 0)) throw std::invalid_argument("ReadDisparityTruth: truth_scale must be > 0");
  if (path.extension() == ".pfm") {
    cv::Mat t = ReadPfm(path);
    if (t.type() != CV_32FC1) throw std::runtime_error(path.string() + ": truth PFM must have one channel");
    for (int y = 0; y < t.rows; ++y) {
      float* v = t.ptr<float>(y);
      for (int x = 0; x < t.cols; ++x)
        if (!std::isfinite(v[x])) v[x] = 0;
    }
    return t;
  }
  const cv::Mat raw = cv::imread(path.string(), cv::IMREAD_UNCHANGED);
  if (raw.empty()) throw std::runtime_error(path.string() + ": cannot read truth image");
  if (raw.depth() != CV_8U && raw.depth() != CV_16U)
    throw std::runtime_error(path.string() + ": truth image must be 8- or 16-bit");
  cv::Mat single = raw;
  if (raw.channels() > 1) cv::extractChannel(raw, single, 0);
  cv::Mat truth;
  single.convertTo(truth, CV_32F, 1.0 / truth_scale);
  return truth;
}

void HalveStereoPairWithTruth(StereoPairWithTruth& pair) {
  const cv::Size half((pair.left.cols + 1) / 2, (pair.left.rows + 1) / 2);
  cv::Mat l, r;
  cv::resize(pair.left, l, half, 0, 0, cv::INTER_AREA);
  cv::resize(pair.right, r, half, 0, 0, cv::INTER_AREA);
  pair.left = l;
  pair.right = r;
  if (pair.truth_px.empty()) return;
  cv::Mat known = pair.truth_px > 0, known_f, mean, known_mean;
  known.convertTo(known_f, CV_32F, 1.0 / 255.0);
  cv::resize(pair.truth_px, mean, half, 0, 0, cv::INTER_AREA);
  cv::resize(known_f, known_mean, half, 0, 0, cv::INTER_AREA);
  // Disparities scale with the image width.
  const double scale = static_cast<double>(half.width) / pair.truth_px.cols;
  cv::Mat truth(half, CV_32FC1);
  for (int y = 0; y < half.height; ++y)
    for (int x = 0; x < half.width; ++x)
      truth.at<float>(y, x) =
          known_mean.at<float>(y, x) > 0.999f ? static_cast<float>(mean.at<float>(y, x) * scale) : 0.0f;
  pair.truth_px = truth;
}

StereoPairWithTruth LoadStereoPairWithTruth(const std::filesystem::path& left, const std::filesystem::path& right,
                                            const std::filesystem::path& truth, double truth_scale, int downscale) {
  if (downscale != 1 && downscale != 2) throw std::invalid_argument("LoadStereoPairWithTruth: downscale must be 1 or 2");
  StereoPairWithTruth pair;
  // Declared sizes checked before decoding (image_file.h).
  pair.left = ReadImageFileChecked(left.string());
  pair.right = ReadImageFileChecked(right.string());
  if (pair.right.size() != pair.left.size())
    throw std::runtime_error(right.string() + ": size differs from " + left.string());
  pair.truth_px = ReadDisparityTruth(truth, truth_scale);
  if (pair.truth_px.size() != pair.left.size())
    throw std::runtime_error(truth.string() + ": size differs from " + left.string());
  if (downscale == 2) HalveStereoPairWithTruth(pair);
  return pair;
}

}  // namespace raven::dense
