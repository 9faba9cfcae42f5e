#include "raven/eval/matching.h"

#include <algorithm>
#include <cmath>

namespace raven::eval {
namespace {

// Shares and distances closer than this are ties: boxes are small integers
// or simple fractions, so real differences are far larger.
constexpr double kTieEpsilon = 1e-9;

// Slack on the disparity tolerance so that a disparity exactly one pixel off
// is not refused because 2.9 - 1.9 is 1.0000000000000002 in binary.
constexpr double kToleranceSlackPx = 1e-9;

double Norm(const std::array<double, 3>& p) { return std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]); }

double Length1D(double a0, double a1, double b0, double b1) {
  return std::max(0.0, std::min(a1, b1) - std::max(a0, b0));
}

}  // namespace

double OverlapArea(const BoxPx& a, const BoxPx& b) {
  if (a.Area() <= 0 || b.Area() <= 0) return 0.0;
  return Length1D(a.x, a.x + a.w, b.x, b.x + b.w) * Length1D(a.y, a.y + a.h, b.y, b.y + b.h);
}

double ContainedFraction(const BoxPx& detection, const BoxPx& truth, double margin_px) {
  const double tx0 = truth.x - margin_px;
  const double ty0 = truth.y - margin_px;
  const double tx1 = truth.x + std::max(0.0, truth.w) + margin_px;
  const double ty1 = truth.y + std::max(0.0, truth.h) + margin_px;
  const double area = detection.Area();
  if (area <= 0) {
    const double cx = detection.x + std::max(0.0, detection.w) / 2;
    const double cy = detection.y + std::max(0.0, detection.h) / 2;
    return (cx >= tx0 && cx <= tx1 && cy >= ty0 && cy <= ty1) ? 1.0 : 0.0;
  }
  const double inside = Length1D(detection.x, detection.x + detection.w, tx0, tx1) *
                        Length1D(detection.y, detection.y + detection.h, ty0, ty1);
  return std::min(1.0, inside / area);
}

std::vector<int> AssignDetections(const std::vector<Detection>& detections,
                                  const std::vector<TruthObject>& objects,
                                  const EvalOptions& options) {
  std::vector<double> distance(objects.size());
  for (size_t i = 0; i < objects.size(); ++i) distance[i] = Norm(objects[i].position_m);

  std::vector<int> owner(detections.size(), -1);
  for (size_t d = 0; d < detections.size(); ++d) {
    double best_share = 0;
    for (size_t o = 0; o < objects.size(); ++o) {
      const double share =
          ContainedFraction(detections[d].bbox, objects[o].bbox, options.box_margin_px);
      // The containment threshold itself gets the tie slack too: 0.5 must
      // accept a window exactly half on the object.
      if (share + kTieEpsilon < options.containment) continue;
      const bool better = owner[d] < 0 || share > best_share + kTieEpsilon ||
                          (std::abs(share - best_share) <= kTieEpsilon &&
                           distance[o] + kTieEpsilon < distance[static_cast<size_t>(owner[d])]);
      if (better) {
        owner[d] = static_cast<int>(o);
        best_share = share;
      }
    }
  }
  return owner;
}

std::optional<double> JudgedDisparityPx(const Detection& detection, const TruthObject& truth,
                                        const EvalOptions& options) {
  if (options.correspondence == Correspondence::kDisparity) return detection.disparity_px;
  const double z_det = detection.position_m[2];
  const double z_true = truth.position_m[2];
  if (!(z_det > 0) || !(z_true > 0) || !std::isfinite(z_det) || !std::isfinite(z_true))
    return std::nullopt;
  return truth.disparity_px * z_true / z_det;
}

bool IsCorrectlyCorresponded(const Detection& detection, const TruthObject& truth,
                             const EvalOptions& options) {
  const std::optional<double> judged = JudgedDisparityPx(detection, truth, options);
  if (!judged || !std::isfinite(*judged)) return false;
  return std::abs(*judged - truth.disparity_px) <= options.disparity_tolerance_px + kToleranceSlackPx;
}

const char* ErrorKindName(int kind) {
  static constexpr const char* kNames[kNumErrorKinds] = {"x", "y", "z", "range", "width", "height"};
  return kind >= 0 && kind < kNumErrorKinds ? kNames[kind] : "unknown";
}

const char* ErrorKindKey(int kind) {
  static constexpr const char* kKeys[kNumErrorKinds] = {"ex", "ey", "ez", "er", "ew", "eh"};
  return kind >= 0 && kind < kNumErrorKinds ? kKeys[kind] : "e?";
}

RelativeErrors ComputeRelativeErrors(const Detection& detection, const TruthObject& truth) {
  RelativeErrors e;
  // Thesis 4.5 (Table 4.1, Figures 4.15-4.30): positional errors are
  // relative to the straight-line distance, not to each coordinate, so that
  // a lateral error on a target dead ahead (x_true = 0) is still defined.
  const double distance = Norm(truth.position_m);
  if (distance > 0 && std::isfinite(distance)) {
    for (int k = 0; k < 3; ++k) e[k] = (detection.position_m[k] - truth.position_m[k]) / distance;
    e[kErrorRange] = (Norm(detection.position_m) - distance) / distance;
  }
  if (truth.size_m[0] > 0) e[kErrorWidth] = (detection.size_m[0] - truth.size_m[0]) / truth.size_m[0];
  if (truth.size_m[1] > 0) e[kErrorHeight] = (detection.size_m[1] - truth.size_m[1]) / truth.size_m[1];
  for (auto& v : e)
    if (v && !std::isfinite(*v)) v.reset();
  return e;
}

}  // namespace raven::eval
