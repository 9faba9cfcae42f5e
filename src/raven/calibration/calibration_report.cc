#include "raven/calibration/calibration_report.h"

#include <cmath>
#include <functional>
#include <memory>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "raven/core/view_angle_model.h"

namespace raven::calibration {
namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;

// Builds, from the training targets, something that ranges a target.
using ModelBuilder = std::function<Ranger(const std::vector<CrosshairSample>& train)>;

// Ranges through the geometry the pipeline would build from rig.
Ranger OwningRanger(const Rig& rig) {
  std::shared_ptr<const StereoGeometry> geometry = MakeStereoGeometry(rig);
  return [geometry](const CrosshairSample& s) {
    return RangeRawMatch(*geometry, s.right_px, s.left_px);
  };
}

// The thesis's own ideal model: eq. 3-7 and eq. 3-12 as printed (the
// factor 1/2 - j/m halves tan(beta)), eq. 3-19.
Ranger PrintedRanger(const Rig& rig) {
  auto model = std::make_shared<const ViewAngleModel>(IdealRig(rig));
  return [model](const CrosshairSample& s) {
    const double alpha1 = model->AlphaFromColumn(s.right_px.x);
    const double alpha2 = model->AlphaFromColumn(s.left_px.x);
    const double beta1 = model->BetaFromRowAsPrinted(s.right_px.y, alpha1);
    return model->Triangulate(alpha1, alpha2, beta1);
  };
}

RelativeErrors LeaveOneOut(const std::vector<CrosshairSample>& samples, const ModelBuilder& build) {
  RelativeErrors sum;
  for (size_t i = 0; i < samples.size(); ++i) {
    std::vector<CrosshairSample> train;
    train.reserve(samples.size() - 1);
    for (size_t k = 0; k < samples.size(); ++k)
      if (k != i) train.push_back(samples[k]);
    const RelativeErrors one = MeasureRelativeErrors({samples[i]}, build(train));
    sum.x += one.x * one.targets;
    sum.y += one.y * one.targets;
    sum.z += one.z * one.targets;
    sum.targets += one.targets;
    sum.failed += one.failed;
  }
  if (sum.targets > 0) {
    sum.x /= sum.targets;
    sum.y /= sum.targets;
    sum.z /= sum.targets;
  }
  return sum;
}

std::string Percent(double fraction) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(2);
  s << 100.0 * fraction;
  return s.str();
}

std::string Fixed(double v, int digits) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(digits);
  s << v;
  return s.str();
}

nlohmann::json ErrorsJson(const RelativeErrors& e) {
  return {{"x", e.x}, {"y", e.y}, {"z", e.z}, {"targets", e.targets}, {"failed", e.failed}};
}

}  // namespace

std::string CalibrationReportOptions::Check() const {
  if (std::string e = fit.Check(); !e.empty()) return "fit." + e;
  for (int d : extra_polynomial_degrees)
    if (d < 1 || d > 7) return "extra_polynomial_degrees: each must be in [1, 7]";
  for (int b : extra_range_bands)
    if (b < 1 || b > 16) return "extra_range_bands: each must be in [1, 16]";
  if (chessboard_rig && !chessboard_rig->calibration)
    return "chessboard_rig: has no OpenCV calibration (M1..T)";
  return {};
}

CalibrationReport BuildCalibrationReport(const Rig& rig, const std::vector<CrosshairSample>& samples,
                                         const CalibrationReportOptions& options) {
  if (const std::string e = options.Check(); !e.empty())
    throw std::invalid_argument("CalibrationReportOptions: " + e);
  if (const std::string e = rig.Check(); !e.empty()) throw std::invalid_argument("rig: " + e);
  if (samples.size() < 12)
    throw std::invalid_argument("BuildCalibrationReport: needs at least 12 targets, got " +
                                std::to_string(samples.size()));
  CalibrationReport report;
  report.targets = static_cast<int>(samples.size());
  report.models = FitCrosshairModels(rig, samples, options.fit);
  report.known_points = CalibrateFromKnownPoints(rig, samples);

  auto add = [&](const std::string& model, const std::string& source, const ModelBuilder& build,
                 bool fitted) {
    ReportRow row;
    row.model = model;
    row.source = source;
    row.errors = MeasureRelativeErrors(samples, build(samples));
    if (fitted && options.cross_validate) row.cross_validated = LeaveOneOut(samples, build);
    report.rows.push_back(row);
  };
  auto published = [&](const std::string& model, double x, double y, double z) {
    ReportRow row;
    row.model = model;
    row.source = "published (Formwalt 2000, Table 4.1)";
    row.published = std::array<double, 3>{x, y, z};
    report.rows.push_back(row);
  };
  const CrosshairFitOptions fit = options.fit;
  auto fitted_with = [&rig](const CrosshairFitOptions& f, CrosshairModel which) -> ModelBuilder {
    return [&rig, f, which](const std::vector<CrosshairSample>& train) {
      return OwningRanger(RigWithModel(rig, FitCrosshairModels(rig, train, f), which));
    };
  };
  const std::string nominal = "nominal rig.yml (" + Fixed(rig.hfov_deg, 1) + " x " +
                              Fixed(rig.vfov_deg, 1) + " deg)";

  published("Thesis: before (ideal model)", 0.0296, 0.0150, 0.4255);
  published("Thesis: after (first-order models)", 0.0191, 0.0112, 0.0242);
  add("Ideal, eq. 3-7 + eq. 3-12 as printed", nominal,
      [&rig](const std::vector<CrosshairSample>&) { return PrintedRanger(rig); }, false);
  add("Ideal, eq. 3-7 + eq. 3-12 corrected (CONTRACT \"before\")", nominal,
      [&rig](const std::vector<CrosshairSample>&) { return OwningRanger(IdealRig(rig)); }, false);
  add("Ideal + printed eq. 3-12, effective view angles of eq. 4-1", "fitted (eq. 4-1)",
      [&rig, fit](const std::vector<CrosshairSample>& train) {
        const CrosshairModels m = FitCrosshairModels(rig, train, fit);
        Rig r = IdealRig(rig);
        r.hfov_deg = m.effective_alpha_max_deg;
        r.vfov_deg = m.effective_beta_max_printed_deg;
        return PrintedRanger(r);
      },
      true);
  add("Ideal + corrected eq. 3-12, effective view angles of eq. 4-1", "fitted (eq. 4-1)",
      [&rig, fit](const std::vector<CrosshairSample>& train) {
        const CrosshairModels m = FitCrosshairModels(rig, train, fit);
        Rig r = IdealRig(rig);
        r.hfov_deg = m.effective_alpha_max_deg;
        r.vfov_deg = m.effective_beta_max_deg;
        return OwningRanger(r);
      },
      true);
  add("First-order alpha/beta models (4.5, the thesis's correction)", "fitted",
      fitted_with(fit, CrosshairModel::kLinear), true);
  std::vector<int> bands{fit.range_bands};
  bands.insert(bands.end(), options.extra_range_bands.begin(), options.extra_range_bands.end());
  for (int b : bands) {
    CrosshairFitOptions f = fit;
    f.range_bands = b;
    add("Range-dependent first-order models, " + std::to_string(b) + " disparity bands (4.5.1)",
        "fitted", fitted_with(f, CrosshairModel::kRangeBands), true);
  }
  std::vector<int> degrees{fit.polynomial_degree};
  degrees.insert(degrees.end(), options.extra_polynomial_degrees.begin(),
                 options.extra_polynomial_degrees.end());
  for (int d : degrees) {
    CrosshairFitOptions f = fit;
    f.polynomial_degree = d;
    add("Polynomial alpha(u, v), beta(u, v), degree " + std::to_string(d) + " (4.5.1)", "fitted",
        fitted_with(f, CrosshairModel::kPolynomial), true);
  }
  add("OpenCV model (k1, k2), the targets as known 3-D points", "fitted (calibrateCamera + stereoCalibrate)",
      [&rig](const std::vector<CrosshairSample>& train) {
        Rig r = IdealRig(rig);
        r.calibration = CalibrateFromKnownPoints(rig, train).calibration;
        return OwningRanger(r);
      },
      true);
  if (options.chessboard_rig) {
    const Rig board = *options.chessboard_rig;
    add("OpenCV model, chessboard calibration (M1..T)", "chessboard rig.yml",
        [board](const std::vector<CrosshairSample>&) { return OwningRanger(board); }, false);
  }
  return report;
}

std::string FormatCalibrationReport(const CalibrationReport& report) {
  std::ostringstream out;
  out << "Relative errors of the " << report.targets
      << " cross-hair targets (mean |error| / straight-line distance, %; thesis Table 4.1)\n\n";
  out << "| model | parameters | x | y | z | x (LOO) | y (LOO) | z (LOO) |\n";
  out << "|---|---|---:|---:|---:|---:|---:|---:|\n";
  for (const ReportRow& row : report.rows) {
    out << "| " << row.model << " | " << row.source << " | ";
    if (row.published) {
      out << Percent((*row.published)[0]) << " | " << Percent((*row.published)[1]) << " | "
          << Percent((*row.published)[2]) << " | | | |\n";
      continue;
    }
    const RelativeErrors& e = *row.errors;
    out << Percent(e.x) << " | " << Percent(e.y) << " | " << Percent(e.z) << " | ";
    if (row.cross_validated) {
      const RelativeErrors& c = *row.cross_validated;
      out << Percent(c.x) << " | " << Percent(c.y) << " | " << Percent(c.z) << " |";
    } else {
      out << "- | - | - |";
    }
    if (e.failed > 0) out << " (" << e.failed << " targets failed to range)";
    out << "\n";
  }
  const CrosshairModels& m = report.models;
  out << "\nLOO: leave one target out (refit without it, then range it).\n\n";
  out << "First-order models (Figures 4.12-4.13): alpha = "
      << Fixed(m.alpha_linear.model.slope_deg_per_px, 5) << " u " << std::showpos
      << Fixed(m.alpha_linear.model.intercept_deg, 4) << std::noshowpos << " deg (RMS "
      << Fixed(m.alpha_linear.rms_deg, 3) << " deg), beta = "
      << Fixed(m.beta_linear.model.slope_deg_per_px, 5) << " v " << std::showpos
      << Fixed(m.beta_linear.model.intercept_deg, 4) << std::noshowpos << " deg (RMS "
      << Fixed(m.beta_linear.rms_deg, 3) << " deg); polynomial degree "
      << m.alpha_poly.model.coefficients.rows - 1 << ": RMS " << Fixed(m.alpha_poly.rms_deg, 4)
      << " / " << Fixed(m.beta_poly.rms_deg, 4) << " deg.\n";
  out << "Effective view angles (eq. 4-1): alpha_max = " << Fixed(m.effective_alpha_max_deg, 3)
      << " deg (thesis 55.023); beta_max(0) = " << Fixed(m.effective_beta_max_deg, 3)
      << " deg with eq. 3-12 as corrected, " << Fixed(m.effective_beta_max_printed_deg, 3)
      << " deg with eq. 3-12 as printed (thesis 73.610).\n";
  const double halving = 2.0 * std::atan(0.5 * std::tan(0.5 * m.effective_beta_max_printed_deg *
                                                        kDegToRad)) / kDegToRad;
  out << "The printed eq. 3-12 halves tan(beta); a fit of it compensates with tan(beta_eff/2) = "
         "2 tan(beta/2): "
      << Fixed(m.effective_beta_max_printed_deg, 3) << " deg corresponds to a true " << Fixed(halving, 2)
      << " deg, and the thesis's 73.610 to 41.0 deg, its cameras' rating: the thesis's "
         "\"fisheye ... most pronounced in the vertical direction\" is, to first order, the "
         "factor 1/2 of its printed eq. 3-12.\n";
  const OpenCvCalibration& c = report.known_points.calibration;
  out << "OpenCV from the targets: RMS " << Fixed(report.known_points.rms_px, 3)
      << " px; right camera fx " << Fixed(c.M2.at<double>(0, 0), 2) << " fy "
      << Fixed(c.M2.at<double>(1, 1), 2) << " k1 " << Fixed(c.D2.at<double>(0), 4) << " k2 "
      << Fixed(c.D2.at<double>(1), 4) << ".\n";
  return out.str();
}

nlohmann::json CalibrationReportJson(const CalibrationReport& report) {
  nlohmann::json rows = nlohmann::json::array();
  for (const ReportRow& row : report.rows) {
    nlohmann::json j{{"model", row.model}, {"parameters", row.source}};
    if (row.published)
      j["published"] = {{"x", (*row.published)[0]}, {"y", (*row.published)[1]},
                        {"z", (*row.published)[2]}};
    if (row.errors) j["errors"] = ErrorsJson(*row.errors);
    if (row.cross_validated) j["loo"] = ErrorsJson(*row.cross_validated);
    rows.push_back(j);
  }
  const CrosshairModels& m = report.models;
  return {{"targets", report.targets},
          {"rows", rows},
          {"effective_deg",
           {{"alpha_max", m.effective_alpha_max_deg},
            {"beta_max", m.effective_beta_max_deg},
            {"beta_max_printed", m.effective_beta_max_printed_deg}}},
          {"known_points_rms_px", report.known_points.rms_px}};
}

}  // namespace raven::calibration
