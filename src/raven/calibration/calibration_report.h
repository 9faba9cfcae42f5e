// The thesis's Table 4.1 reproduced and extended (raven calibrate report):
// relative x, y, z errors of the cross-hair targets ranged with the ideal
// model of 3.7 (eq. 3-12 as printed and as corrected), with the effective
// view angles of eq. 4-1, with the thesis's first-order models (4.5), with
// the range-dependent and polynomial models 4.5.1 recommends, and with
// OpenCV's full camera model (from the same targets as known 3-D points,
// and, when given, from a chessboard calibration of the same cameras).
//
// Every fitted model is also cross-validated, leave one target out: the
// model is refitted without the target, which is then ranged with it. The
// in-sample numbers are what Table 4.1 reports; the cross-validated ones
// say what to expect on a target the calibration did not see.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "raven/calibration/crosshair_calibration.h"

namespace raven::calibration {

struct CalibrationReportOptions {
  CrosshairFitOptions fit;  // the fits behind the linear, range and polynomial rows
  // Extra polynomial degrees reported besides fit.polynomial_degree
  // (2: shows that the even quadratic cannot follow barrel distortion).
  std::vector<int> extra_polynomial_degrees{2};
  // Extra band counts reported besides fit.range_bands (4: one per depth
  // of the thesis's set).
  std::vector<int> extra_range_bands{4};
  // Leave-one-target-out cross-validation of every fitted row.
  bool cross_validate = true;
  // A rig with M1..T from `raven calibrate chessboard` of the same cameras:
  // adds the "OpenCV model, chessboard" row (nothing to refit: not
  // cross-validated).
  std::optional<Rig> chessboard_rig;
  std::string Check() const;
};

struct ReportRow {
  std::string model;   // what ranged the targets
  std::string source;  // where its parameters come from ("nominal rig.yml", "fitted", ...)
  std::optional<RelativeErrors> errors;           // all targets (Table 4.1: in-sample); empty for published rows
  std::optional<RelativeErrors> cross_validated;  // leave-one-target-out
  std::optional<std::array<double, 3>> published; // the thesis's own numbers (fractions), for reference rows
};

struct CalibrationReport {
  int targets = 0;
  CrosshairModels models;                // fitted on all targets
  KnownPointsCalibration known_points;   // OpenCV's model from the targets
  std::vector<ReportRow> rows;
};

// Throws std::invalid_argument with fewer than 12 targets (the known-points
// calibration's minimum) or for bad options.
CalibrationReport BuildCalibrationReport(const Rig& rig, const std::vector<CrosshairSample>& samples,
                                         const CalibrationReportOptions& options = {});

// The report as Markdown: the table (percentages, 2 decimals), then the
// effective view angles of eq. 4-1 and what they explain.
std::string FormatCalibrationReport(const CalibrationReport& report);

// The report as one JSON object (fractions), for scripts.
nlohmann::json CalibrationReportJson(const CalibrationReport& report);

}  // namespace raven::calibration
