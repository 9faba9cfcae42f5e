#include "raven/recognition/ncc_baseline.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

namespace raven::recognition {

std::string NccBaselineOptions::Check() const {
  if (size_px < 4 || size_px > 256) return "size_px: must be in [4, 256], got " + std::to_string(size_px);
  if (!(margin_position >= 0.0 && margin_position <= 1.0)) return "margin_position: must be in [0, 1]";
  return {};
}

void NccBaseline::Prepare(const cv::Mat& bgr, const cv::Rect& box, cv::Mat& out) const {
  const cv::Mat roi = bgr(box);
  const bool shrink = box.width > options_.size_px || box.height > options_.size_px;
  cv::resize(roi, out, cv::Size(options_.size_px, options_.size_px), 0, 0,
             shrink ? cv::INTER_AREA : cv::INTER_LINEAR);
}

void NccBaseline::Normalise(const cv::Mat& image, float* out) {
  // TM_CCOEFF_NORMED of two images of the same size: each channel's mean
  // removed, then the sum over pixels and channels of the products over the
  // product of the two L2 norms (OpenCV's definition). Precomputing the
  // zero-mean, unit-norm vector of every template turns each comparison
  // into one dot product.
  const int n = image.rows * image.cols;
  double mean[3] = {0, 0, 0};
  for (int y = 0; y < image.rows; ++y) {
    const uchar* row = image.ptr<uchar>(y);
    for (int x = 0; x < image.cols; ++x)
      for (int c = 0; c < 3; ++c) mean[c] += row[3 * x + c];
  }
  for (double& m : mean) m /= n;
  double norm2 = 0;
  float* o = out;
  for (int y = 0; y < image.rows; ++y) {
    const uchar* row = image.ptr<uchar>(y);
    for (int x = 0; x < image.cols; ++x)
      for (int c = 0; c < 3; ++c) {
        const double v = row[3 * x + c] - mean[c];
        *o++ = static_cast<float>(v);
        norm2 += v * v;
      }
  }
  // A flat image has no defined correlation: a zero vector, correlation 0
  // with everything (uncorrelated).
  const float scale = norm2 > 1e-9 ? static_cast<float>(1.0 / std::sqrt(norm2)) : 0.0f;
  for (int i = 0; i < 3 * n; ++i) out[i] *= scale;
}

double NccBaseline::Correlation(const cv::Mat& a, const cv::Mat& b) {
  if (a.type() != CV_8UC3 || b.type() != CV_8UC3 || a.size() != b.size() || a.empty())
    throw std::invalid_argument("NccBaseline::Correlation: two non-empty CV_8UC3 images of one size expected");
  std::vector<float> va(3 * a.total()), vb(3 * b.total());
  Normalise(a, va.data());
  Normalise(b, vb.data());
  return std::clamp(Dot(va.data(), vb.data(), static_cast<int>(va.size())), -1.0, 1.0);
}

double NccBaseline::Dot(const float* a, const float* b, int n) {
  float sum = 0.0f;
  for (int i = 0; i < n; ++i) sum += a[i] * b[i];
  return sum;
}

NccBaseline::NccBaseline(const std::vector<LabelledImage>& views, const NccBaselineOptions& options)
    : options_(options) {
  if (const std::string e = options.Check(); !e.empty()) throw std::invalid_argument("ncc baseline options: " + e);
  if (views.empty()) throw std::invalid_argument("NccBaseline: no views");
  vector_size_ = 3 * options_.size_px * options_.size_px;
  object_vector_.resize(vector_size_);
  std::map<std::string, int> count;
  for (const LabelledImage& v : views) ++count[v.label];
  for (const auto& [label, n] : count) {
    if (n < 2) throw std::invalid_argument("NccBaseline: label '" + label + "' has fewer than two views");
    labels_.push_back(label);
  }
  cv::Mat bgr;
  for (const LabelledImage& v : views) {
    if (v.image.type() == CV_8UC4) cv::cvtColor(v.image, bgr, cv::COLOR_BGRA2BGR);
    else if (v.image.type() == CV_8UC3) bgr = v.image;
    else throw std::invalid_argument(v.source + ": expected an 8-bit BGR or BGRA image");
    cv::Mat t;
    Prepare(bgr, cv::Rect(0, 0, bgr.cols, bgr.rows), t);
    const size_t at = templates_.size();
    templates_.resize(at + vector_size_);
    Normalise(t, templates_.data() + at);
    template_label_.push_back(static_cast<int>(std::find(labels_.begin(), labels_.end(), v.label) - labels_.begin()));
  }
  const size_t n = template_label_.size(), nl = labels_.size();
  if (!options_.leave_one_out) {
    thresholds_.assign(nl, 0.5);
    return;
  }
  // Leave-one-out: per view, the best correlation with each label's other
  // views; distance 1 - ncc.
  std::vector<std::vector<double>> distance(nl, std::vector<double>(n, std::numeric_limits<double>::infinity()));
  for (size_t a = 0; a < n; ++a)
    for (size_t b = 0; b < n; ++b) {
      if (a == b) continue;
      const double d = 1.0 - std::clamp(Dot(&templates_[a * vector_size_], &templates_[b * vector_size_],
                                           vector_size_), -1.0, 1.0);
      double& best = distance[template_label_[b]][a];
      best = std::min(best, d);
    }
  thresholds_.resize(nl);
  for (size_t t = 0; t < nl; ++t) {
    std::vector<double> pos, neg;
    for (size_t a = 0; a < n; ++a) (template_label_[a] == static_cast<int>(t) ? pos : neg).push_back(distance[t][a]);
    thresholds_[t] = ChooseThreshold(pos, neg, options_.margin_position).threshold;
  }
}

void NccBaseline::LabelCorrelations(const cv::Mat& bgr, const cv::Rect& box, std::vector<double>& out) {
  out.assign(labels_.size(), -1.0);
  const cv::Rect clipped = box & cv::Rect(0, 0, bgr.cols, bgr.rows);
  if (clipped.width < 1 || clipped.height < 1) return;
  Prepare(bgr, clipped, object_);
  Normalise(object_, object_vector_.data());
  for (size_t i = 0; i < template_label_.size(); ++i) {
    double& best = out[template_label_[i]];
    best = std::max(best, std::clamp(Dot(object_vector_.data(), &templates_[i * vector_size_], vector_size_),
                                     -1.0, 1.0));
  }
}

NccBaseline::Result NccBaseline::Classify(const cv::Mat& bgr, const cv::Rect& box) {
  if (bgr.type() != CV_8UC3) throw std::invalid_argument("NccBaseline::Classify: image must be CV_8UC3");
  std::vector<double> per_label;
  LabelCorrelations(bgr, box, per_label);
  Result r;
  int best = -1;
  for (size_t t = 0; t < per_label.size(); ++t)
    if (best < 0 || per_label[t] > per_label[best]) best = static_cast<int>(t);
  if (best < 0) return r;
  r.ncc = per_label[best];
  if (1.0 - r.ncc <= thresholds_[best]) r.label_index = best;
  return r;
}

}  // namespace raven::recognition
