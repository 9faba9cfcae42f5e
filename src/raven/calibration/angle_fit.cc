#include "raven/calibration/angle_fit.h"

#include <cmath>
#include <functional>
#include <numbers>
#include <stdexcept>

#include <Eigen/Dense>

#include "raven/core/view_angle_model.h"

namespace raven::calibration {
namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;

// Golden-section search for the minimum of a unimodal f on [lo, hi].
double MinimiseOnInterval(const std::function<double(double)>& f, double lo, double hi) {
  const double ratio = 0.5 * (std::sqrt(5.0) - 1.0);
  double a = lo, b = hi;
  double c = b - ratio * (b - a), d = a + ratio * (b - a);
  double fc = f(c), fd = f(d);
  for (int i = 0; i < 200 && b - a > 1e-12; ++i) {
    if (fc < fd) {
      b = d;
      d = c;
      fd = fc;
      c = b - ratio * (b - a);
      fc = f(c);
    } else {
      a = c;
      c = d;
      fc = fd;
      d = a + ratio * (b - a);
      fd = f(d);
    }
  }
  return 0.5 * (a + b);
}

}  // namespace

LinearAngleFit FitLinearAngle(const std::vector<AngleSample>& samples, AngleAxis axis) {
  if (samples.size() < 2) throw std::invalid_argument("FitLinearAngle: needs at least 2 samples");
  // Centred sums: the normal equations stay well conditioned for any image size.
  double mean_p = 0, mean_a = 0;
  for (const AngleSample& s : samples) {
    mean_p += axis == AngleAxis::kAlpha ? s.u : s.v;
    mean_a += s.angle_deg;
  }
  mean_p /= samples.size();
  mean_a /= samples.size();
  double spp = 0, spa = 0;
  for (const AngleSample& s : samples) {
    const double p = (axis == AngleAxis::kAlpha ? s.u : s.v) - mean_p;
    spp += p * p;
    spa += p * (s.angle_deg - mean_a);
  }
  if (!(spp > 0)) throw std::invalid_argument("FitLinearAngle: all samples at one pixel coordinate");
  LinearAngleFit fit;
  fit.model.slope_deg_per_px = spa / spp;
  fit.model.intercept_deg = mean_a - fit.model.slope_deg_per_px * mean_p;
  double ss = 0;
  for (const AngleSample& s : samples) {
    const double p = axis == AngleAxis::kAlpha ? s.u : s.v;
    const double r = s.angle_deg - (fit.model.slope_deg_per_px * p + fit.model.intercept_deg);
    ss += r * r;
  }
  fit.rms_deg = std::sqrt(ss / samples.size());
  fit.samples = static_cast<int>(samples.size());
  return fit;
}

PolynomialAngleFit FitPolynomialAngle(const std::vector<AngleSample>& samples, const Rig& rig,
                                      int degree) {
  if (degree < 1 || degree > 7)
    throw std::invalid_argument("FitPolynomialAngle: degree must be in [1, 7], got " +
                                std::to_string(degree));
  const int terms = (degree + 1) * (degree + 2) / 2;
  if (static_cast<int>(samples.size()) < terms)
    throw std::invalid_argument("FitPolynomialAngle: degree " + std::to_string(degree) + " needs " +
                                std::to_string(terms) + " samples, got " +
                                std::to_string(samples.size()));
  Eigen::MatrixXd a(samples.size(), terms);
  Eigen::VectorXd b(samples.size());
  for (size_t k = 0; k < samples.size(); ++k) {
    const Eigen::Vector2d n = NormalisedPixel(rig, samples[k].u, samples[k].v);
    int t = 0;
    for (int i = 0; i <= degree; ++i)
      for (int j = 0; i + j <= degree; ++j) a(k, t++) = std::pow(n.x(), i) * std::pow(n.y(), j);
    b(k) = samples[k].angle_deg;
  }
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(a);
  const Eigen::VectorXd c = qr.solve(b);
  PolynomialAngleFit fit;
  fit.model.coefficients = cv::Mat::zeros(degree + 1, degree + 1, CV_64F);
  int t = 0;
  for (int i = 0; i <= degree; ++i)
    for (int j = 0; i + j <= degree; ++j) fit.model.coefficients.at<double>(i, j) = c(t++);
  fit.rms_deg = std::sqrt((a * c - b).squaredNorm() / samples.size());
  fit.samples = static_cast<int>(samples.size());
  fit.terms = terms;
  return fit;
}

double EffectiveAlphaMaxDeg(const LinearAngleModel& alpha, int width) {
  if (width < 2) throw std::invalid_argument("EffectiveAlphaMaxDeg: width must be >= 2");
  auto cost = [&](double fov_deg) {
    const double t = std::tan(0.5 * fov_deg * kDegToRad);
    double ss = 0;
    for (int u = 0; u < width; ++u) {
      const double ideal = std::atan((2.0 * (u + 0.5) / width - 1.0) * t) / kDegToRad;  // eq. 3-7
      const double r = ideal - (alpha.slope_deg_per_px * u + alpha.intercept_deg);
      ss += r * r;
    }
    return ss;
  };
  return MinimiseOnInterval(cost, 1.0, 179.0);
}

double EffectiveBetaMaxDeg(const LinearAngleModel& beta, int height, bool as_printed) {
  if (height < 2) throw std::invalid_argument("EffectiveBetaMaxDeg: height must be >= 2");
  auto cost = [&](double fov_deg) {
    const double t = std::tan(0.5 * fov_deg * kDegToRad);
    double ss = 0;
    for (int v = 0; v < height; ++v) {
      const double j = v + 0.5;
      // eq. 3-12 at alpha = 0: factor (1/2 - j/m) as printed, (1 - 2j/m) consistent with 3-11.
      const double factor = as_printed ? 0.5 - j / height : 1.0 - 2.0 * j / height;
      const double ideal = std::atan(factor * t) / kDegToRad;
      const double r = ideal - (beta.slope_deg_per_px * v + beta.intercept_deg);
      ss += r * r;
    }
    return ss;
  };
  return MinimiseOnInterval(cost, 1.0, 179.0);
}

}  // namespace raven::calibration
