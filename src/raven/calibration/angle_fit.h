// Least-squares models of the view angles from calibration targets (thesis
// 4.5, Figures 4.12-4.13): the first-order fits the thesis used, the
// polynomial fits its 4.5.1 recommends, and the "effective" view angles of
// eq. 4-1 that make the ideal model of 3.7 closest to a fitted one.
//
// Angles in degrees (as rig.yml stores the models); pixels are zero-based
// pixel-centre coordinates (column u, row v).
#pragma once

#include <string>
#include <vector>

#include "raven/core/rig.h"

namespace raven::calibration {

// One observation: a pixel and the true view angle of the ray through it.
struct AngleSample {
  double u = 0, v = 0;     // pixel, zero-based column and row
  double angle_deg = 0;    // true alpha (positive right) or beta (positive up)
};

enum class AngleAxis {
  kAlpha,  // the angle is a function of the column (eq. 3-7, Figure 4.12)
  kBeta,   // ... of the row (eq. 3-12, Figure 4.13)
};

struct LinearAngleFit {
  LinearAngleModel model;
  double rms_deg = 0;  // RMS residual of the samples about the line
  int samples = 0;
};

// First-order least squares angle = slope * pixel + intercept, pixel = u
// (kAlpha) or v (kBeta). Throws std::invalid_argument with fewer than two
// samples or when all pixels coincide.
LinearAngleFit FitLinearAngle(const std::vector<AngleSample>& samples, AngleAxis axis);

struct PolynomialAngleFit {
  PolynomialAngleModel model;  // (degree + 1) x (degree + 1), zero above total degree
  double rms_deg = 0;
  int samples = 0;
  int terms = 0;  // monomials un^i vn^j with i + j <= degree
};

// Least squares angle = sum c_ij un^i vn^j over i + j <= degree in the
// rig's normalised pixel coordinates (NormalisedPixel, rig.h). rig gives
// the image size only. Solved by column-pivoting QR on the monomials, which
// the normalisation keeps well conditioned. Throws std::invalid_argument
// when degree is outside [1, 7] or there are fewer samples than terms.
PolynomialAngleFit FitPolynomialAngle(const std::vector<AngleSample>& samples, const Rig& rig,
                                      int degree);

// eq. 4-1: the full horizontal view angle alpha_max for which eq. 3-7 is
// closest, in least squares over every column centre of the image, to the
// linear alpha model, degrees. What the thesis calls the "effective
// manufacturer specification" (55.023 degrees for its cameras).
double EffectiveAlphaMaxDeg(const LinearAngleModel& alpha, int width);

// eq. 4-1: beta_max(0) for which eq. 3-12 at alpha = 0 is closest, over
// every row centre, to the linear beta model, degrees. as_printed selects
// the printed eq. 3-12 (factor 1/2 - j/m), which halves tan(beta): fitted to
// a real camera it gives tan(beta_eff / 2) = 2 tan(beta_true / 2), i.e.
// 73.6 degrees for a 41 degree camera, the thesis's "effective" 73.610.
double EffectiveBetaMaxDeg(const LinearAngleModel& beta, int height, bool as_printed);

}  // namespace raven::calibration
