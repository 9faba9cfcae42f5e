#include "raven/calibration/crosshair_calibration.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include <opencv2/calib3d.hpp>

#include "raven/core/view_angle_model.h"
#include "raven/io/records.h"
#include "raven/io/rig_file.h"
#include "raven/source/image_folder_source.h"

namespace raven::calibration {
namespace {

constexpr double kRadToDeg = 180.0 / std::numbers::pi;
constexpr double kDegToRad = std::numbers::pi / 180.0;

std::string FrameName(int64_t frame) { return "frame " + std::to_string(frame); }

// OpenCV camera axes (y down) from the thesis frame (y up).
cv::Point3f ToOpenCvAxes(const Eigen::Vector3d& p) {
  return cv::Point3f(static_cast<float>(p.x()), static_cast<float>(-p.y()),
                     static_cast<float>(p.z()));
}

cv::Mat NominalCameraMatrix(const Rig& rig) {
  const double fx = 0.5 * rig.image_width / std::tan(0.5 * rig.hfov_deg * kDegToRad);
  const double fy = 0.5 * rig.image_height / std::tan(0.5 * rig.vfov_deg * kDegToRad);
  return (cv::Mat_<double>(3, 3) << fx, 0, 0.5 * (rig.image_width - 1), 0, fy,
          0.5 * (rig.image_height - 1), 0, 0, 1);
}

}  // namespace

std::string CrosshairSequenceOptions::Check() const {
  if (std::string e = extraction.Check(); !e.empty()) return "extraction." + e;
  if (!(search_radius_fraction >= 0 && search_radius_fraction <= 2))
    return "search_radius_fraction: must be in [0, 2]";
  if (!(max_row_difference_fraction > 0 && max_row_difference_fraction <= 1))
    return "max_row_difference_fraction: must be in (0, 1]";
  return {};
}

std::optional<CrosshairSample> ExtractCrosshairSample(const Rig& rig, const cv::Mat& left,
                                                      const cv::Mat& right,
                                                      const Eigen::Vector3d& position_m,
                                                      const CrosshairSequenceOptions& options,
                                                      std::string* why) {
  if (const std::string e = options.Check(); !e.empty())
    throw std::invalid_argument("CrosshairSequenceOptions: " + e);
  const cv::Size size(rig.image_width, rig.image_height);
  if (left.size() != size || right.size() != size)
    throw std::invalid_argument("ExtractCrosshairSample: images must be " +
                                std::to_string(size.width) + "x" + std::to_string(size.height) +
                                " (the rig's size)");
  auto fail = [why](const std::string& reason) -> std::optional<CrosshairSample> {
    if (why) *why = reason;
    return std::nullopt;
  };
  // Look where the nominal rig says the target is, with a wide margin.
  const ViewAngleModel nominal(IdealRig(rig));
  const auto predicted = nominal.Project(position_m);
  cv::Point2d found_px[2];
  for (int side = 0; side < 2; ++side) {
    CrosshairExtractionOptions extraction = options.extraction;
    if (options.search_radius_fraction > 0 && predicted) {
      const double r = options.search_radius_fraction * rig.image_width;
      const double u = side == 0 ? predicted->u_right : predicted->u_left;
      const double v = side == 0 ? predicted->v_right : predicted->v_left;
      extraction.search_window = cv::Rect(static_cast<int>(std::floor(u - r)),
                                          static_cast<int>(std::floor(v - r)),
                                          static_cast<int>(std::ceil(2 * r)) + 1,
                                          static_cast<int>(std::ceil(2 * r)) + 1);
    }
    const CrosshairExtraction e = ExtractCrosshair(side == 0 ? right : left, extraction);
    if (e.status != CrosshairStatus::kFound)
      return fail(std::string(side == 0 ? "right" : "left") + " image: " + ToString(e.status) +
                  " (peak " + std::to_string(static_cast<int>(std::lround(e.contrast))) +
                  " levels)");
    found_px[side] = e.centre_px;
  }
  const double row_difference = std::abs(found_px[1].y - found_px[0].y);
  if (row_difference > options.max_row_difference_fraction * rig.image_height) {
    std::ostringstream reason;
    reason << "the cross is " << row_difference
           << " rows apart in the two images (more than max_row_difference_fraction allows)";
    return fail(reason.str());
  }
  if (!(found_px[1].x > found_px[0].x))
    return fail("the cross is not further right in the left image (perspective constraint); "
                "are the left and right folders swapped?");
  CrosshairSample sample;
  sample.position_m = position_m;
  sample.right_px = found_px[0];
  sample.left_px = found_px[1];
  return sample;
}

CrosshairSequence ReadCrosshairSequence(const std::string& dir,
                                        const CrosshairSequenceOptions& options) {
  if (const std::string e = options.Check(); !e.empty())
    throw std::invalid_argument("CrosshairSequenceOptions: " + e);
  const std::filesystem::path root(dir);
  CrosshairSequence sequence;
  sequence.rig = ReadRigFile((root / "rig.yml").string());
  const std::string truth_path = (root / "truth.jsonl").string();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(truth_path, ec))
    throw std::runtime_error(truth_path + ": no such file (the surveyed target positions)");
  const std::vector<TruthFrame> truth = ReadTruthFile(truth_path);
  sequence.frames = static_cast<int>(truth.size());

  // Each frame's single target.
  std::map<int64_t, const TruthObject*> targets;
  for (const TruthFrame& frame : truth) {
    const TruthObject* target = nullptr;
    int count = 0;
    for (const TruthObject& object : frame.objects) {
      if (object.label != "crosshair") continue;
      target = &object;
      ++count;
    }
    if (count == 1) {
      targets[frame.frame] = target;
    } else {
      sequence.skipped.push_back(FrameName(frame.frame) + ": " + truth_path + " lists " +
                                 std::to_string(count) +
                                 " objects labelled crosshair, expected exactly 1");
    }
  }

  const Rig& rig = sequence.rig;
  SourceOptions source_options;
  source_options.expected_size = cv::Size(rig.image_width, rig.image_height);
  std::unique_ptr<StereoSource> source = OpenImageFolderPair(
      (root / "left").string(), (root / "right").string(), source_options);
  StereoFrame pair;
  std::map<int64_t, bool> seen;
  for (;;) {
    const ReadResult read = source->Read(pair);
    if (read.status == ReadStatus::kEnd) {
      if (!read.reason.empty()) sequence.skipped.push_back("images: " + read.reason);
      break;
    }
    const auto found = targets.find(read.index);
    if (found == targets.end()) continue;  // not a calibration frame (or already reported)
    seen[read.index] = true;
    if (read.status == ReadStatus::kSkipped) {
      sequence.skipped.push_back(FrameName(read.index) + ": " + read.reason);
      continue;
    }
    const TruthObject& target = *found->second;
    const Eigen::Vector3d position(target.position_m[0], target.position_m[1],
                                   target.position_m[2]);
    std::string why;
    auto sample = ExtractCrosshairSample(rig, pair.left, pair.right, position, options, &why);
    if (!sample) {
      sequence.skipped.push_back(FrameName(read.index) + " (" + pair.right_name + "): " + why);
      continue;
    }
    sample->frame = read.index;
    sample->id = target.id;
    sequence.samples.push_back(*sample);
  }
  for (const auto& [frame, target] : targets)
    if (!seen.count(frame)) sequence.skipped.push_back(FrameName(frame) + ": no image pair");
  return sequence;
}

// ---- Ranging ------------------------------------------------------------

RelativeErrors MeasureRelativeErrors(const std::vector<CrosshairSample>& samples,
                                     const Ranger& ranger) {
  RelativeErrors e;
  for (const CrosshairSample& s : samples) {
    const Triangulation t = ranger(s);
    if (t.status != TriangulationStatus::kOk || !t.point_m.allFinite()) {
      ++e.failed;
      continue;
    }
    const double distance = s.position_m.norm();
    const Eigen::Vector3d error = (t.point_m - s.position_m).cwiseAbs() / distance;
    e.x += error.x();
    e.y += error.y();
    e.z += error.z();
    ++e.targets;
  }
  if (e.targets > 0) {
    e.x /= e.targets;
    e.y /= e.targets;
    e.z /= e.targets;
  }
  return e;
}

Triangulation RangeRawMatch(const StereoGeometry& geometry, const cv::Point2d& right_raw,
                            const cv::Point2d& left_raw) {
  const auto* rectified = dynamic_cast<const RectifiedStereo*>(&geometry);
  if (!rectified) return geometry.Triangulate(right_raw.x, right_raw.y, left_raw.x - right_raw.x);
  const OpenCvCalibration& c = *geometry.rig().calibration;
  // The default 5 fixed-point iterations leave ~0.01 px near strongly
  // distorted corners; iterate to convergence instead.
  const cv::TermCriteria criteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 200, 1e-12);
  std::vector<cv::Point2d> in_right{right_raw}, in_left{left_raw}, out_right, out_left;
  cv::undistortPoints(in_right, out_right, c.M2, c.D2, rectified->R2(), rectified->P2(), criteria);
  cv::undistortPoints(in_left, out_left, c.M1, c.D1, rectified->R1(), rectified->P1(), criteria);
  return geometry.Triangulate(out_right[0].x, out_right[0].y, out_left[0].x - out_right[0].x);
}

Ranger GeometryRanger(const StereoGeometry& geometry) {
  return [&geometry](const CrosshairSample& s) {
    return RangeRawMatch(geometry, s.right_px, s.left_px);
  };
}

// ---- Fitting ------------------------------------------------------------

std::string CrosshairFitOptions::Check() const {
  if (polynomial_degree < 1 || polynomial_degree > 7) return "polynomial_degree: must be in [1, 7]";
  if (range_bands < 1 || range_bands > 16) return "range_bands: must be in [1, 16]";
  return {};
}

std::vector<AngleSample> AlphaSamples(const Rig& rig, const std::vector<CrosshairSample>& samples,
                                      bool both_cameras) {
  std::vector<AngleSample> out;
  for (const CrosshairSample& s : samples) {
    const Eigen::Vector3d& p = s.position_m;
    out.push_back({s.right_px.x, s.right_px.y, std::atan2(p.x(), p.z()) * kRadToDeg});
    // The left camera sits at x = -s (eq. 3-14): its alpha is that of x + s.
    if (both_cameras)
      out.push_back({s.left_px.x, s.left_px.y, std::atan2(p.x() + rig.baseline_m, p.z()) * kRadToDeg});
  }
  return out;
}

std::vector<AngleSample> BetaSamples(const std::vector<CrosshairSample>& samples) {
  std::vector<AngleSample> out;
  for (const CrosshairSample& s : samples) {
    const Eigen::Vector3d& p = s.position_m;
    // beta: elevation above the x-z plane (eq. 3-18: y = d sin(beta)).
    out.push_back({s.right_px.x, s.right_px.y,
                   std::atan2(p.y(), std::hypot(p.x(), p.z())) * kRadToDeg});
  }
  return out;
}

CrosshairModels FitCrosshairModels(const Rig& rig, const std::vector<CrosshairSample>& samples,
                                   const CrosshairFitOptions& options) {
  if (const std::string e = options.Check(); !e.empty())
    throw std::invalid_argument("CrosshairFitOptions: " + e);
  if (samples.size() < 2)
    throw std::invalid_argument("FitCrosshairModels: needs at least 2 targets, got " +
                                std::to_string(samples.size()));
  CrosshairModels m;
  const auto alpha = AlphaSamples(rig, samples, options.alpha_from_both_cameras);
  const auto beta = BetaSamples(samples);
  m.alpha_linear = FitLinearAngle(alpha, AngleAxis::kAlpha);
  m.beta_linear = FitLinearAngle(beta, AngleAxis::kBeta);
  m.alpha_poly = FitPolynomialAngle(alpha, rig, options.polynomial_degree);
  m.beta_poly = FitPolynomialAngle(beta, rig, options.polynomial_degree);
  m.effective_alpha_max_deg = EffectiveAlphaMaxDeg(m.alpha_linear.model, rig.image_width);
  m.effective_beta_max_deg = EffectiveBetaMaxDeg(m.beta_linear.model, rig.image_height, false);
  m.effective_beta_max_printed_deg =
      EffectiveBetaMaxDeg(m.beta_linear.model, rig.image_height, true);

  // Range bands: targets sorted by disparity, cut into groups of about
  // equal size; each boundary halfway between the groups' neighbours.
  std::vector<const CrosshairSample*> sorted;
  for (const CrosshairSample& s : samples) sorted.push_back(&s);
  std::stable_sort(sorted.begin(), sorted.end(), [](const auto* a, const auto* b) {
    return a->disparity_px() < b->disparity_px();
  });
  const int bands = std::min<int>(options.range_bands, static_cast<int>(sorted.size()) / 2);
  double lower = 0.0;
  for (int b = 0; b < bands; ++b) {
    const size_t begin = sorted.size() * b / bands, end = sorted.size() * (b + 1) / bands;
    std::vector<CrosshairSample> group;
    for (size_t k = begin; k < end; ++k) group.push_back(*sorted[k]);
    const double upper = b + 1 < bands
                             ? 0.5 * (sorted[end - 1]->disparity_px() + sorted[end]->disparity_px())
                             : static_cast<double>(rig.image_width);
    RangeBandModel band;
    band.min_disparity_px = lower;
    band.max_disparity_px = std::max(upper, lower + 1e-6);
    band.alpha = FitLinearAngle(AlphaSamples(rig, group, options.alpha_from_both_cameras),
                                AngleAxis::kAlpha)
                     .model;
    band.beta = FitLinearAngle(BetaSamples(group), AngleAxis::kBeta).model;
    m.range_bands.push_back(band);
    lower = band.max_disparity_px;
  }
  return m;
}

const char* ToString(CrosshairModel model) {
  switch (model) {
    case CrosshairModel::kLinear: return "linear";
    case CrosshairModel::kRangeBands: return "range";
    case CrosshairModel::kPolynomial: return "poly";
    case CrosshairModel::kOpenCv: return "opencv";
  }
  return "unknown";
}

Rig IdealRig(const Rig& rig) {
  Rig ideal = rig;
  ideal.alpha_model.reset();
  ideal.beta_model.reset();
  ideal.alpha_poly.reset();
  ideal.beta_poly.reset();
  ideal.range_models.clear();
  ideal.calibration.reset();
  return ideal;
}

Rig RigWithModel(const Rig& rig, const CrosshairModels& models, CrosshairModel which,
                 const std::optional<OpenCvCalibration>& opencv) {
  Rig out = IdealRig(rig);
  out.alpha_model = models.alpha_linear.model;
  out.beta_model = models.beta_linear.model;
  // eq. 4-1: the view-angle ratings that best match the fitted models, for
  // every tool that reads only hfov_deg / vfov_deg.
  out.hfov_deg = models.effective_alpha_max_deg;
  out.vfov_deg = models.effective_beta_max_deg;
  switch (which) {
    case CrosshairModel::kLinear: break;
    case CrosshairModel::kRangeBands: out.range_models = models.range_bands; break;
    case CrosshairModel::kPolynomial:
      out.alpha_poly = models.alpha_poly.model;
      out.beta_poly = models.beta_poly.model;
      break;
    case CrosshairModel::kOpenCv:
      if (!opencv) throw std::invalid_argument("RigWithModel: kOpenCv needs a calibration");
      out.calibration = *opencv;
      break;
  }
  if (const std::string e = out.Check(); !e.empty())
    throw std::runtime_error(std::string("the fitted ") + ToString(which) +
                             " model is not usable: " + e);
  return out;
}

KnownPointsCalibration CalibrateFromKnownPoints(const Rig& rig,
                                                const std::vector<CrosshairSample>& samples) {
  if (samples.size() < 12)
    throw std::invalid_argument("CalibrateFromKnownPoints: needs at least 12 targets, got " +
                                std::to_string(samples.size()));
  std::vector<std::vector<cv::Point3f>> object(1);
  std::vector<std::vector<cv::Point2f>> left(1), right(1);
  for (const CrosshairSample& s : samples) {
    object[0].push_back(ToOpenCvAxes(s.position_m));
    left[0].push_back(cv::Point2f(static_cast<float>(s.left_px.x), static_cast<float>(s.left_px.y)));
    right[0].push_back(
        cv::Point2f(static_cast<float>(s.right_px.x), static_cast<float>(s.right_px.y)));
  }
  const cv::Size size(rig.image_width, rig.image_height);
  // A single view of a non-planar object: OpenCV needs the intrinsic guess.
  // The principal points are held at the image centres: from one view a
  // shift of the principal point and a turn of the camera look alike to
  // first order, and a free principal point lets the fit trade one for the
  // other, turning the right camera's frame (the thesis frame) away from the
  // surveyed one. The thesis's calibration mode aims each camera so that
  // its image centre lies on the surveyed axis (4.5), which is this.
  const int flags = cv::CALIB_USE_INTRINSIC_GUESS | cv::CALIB_FIX_PRINCIPAL_POINT |
                    cv::CALIB_FIX_K3 | cv::CALIB_ZERO_TANGENT_DIST;
  const cv::TermCriteria criteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, 1e-9);
  KnownPointsCalibration k;
  OpenCvCalibration& c = k.calibration;
  c.M1 = NominalCameraMatrix(rig);
  c.M2 = NominalCameraMatrix(rig);
  c.D1 = cv::Mat::zeros(1, 5, CV_64F);
  c.D2 = cv::Mat::zeros(1, 5, CV_64F);
  std::vector<cv::Mat> rvecs, tvecs;
  cv::calibrateCamera(object, left, size, c.M1, c.D1, rvecs, tvecs, flags, criteria);
  cv::calibrateCamera(object, right, size, c.M2, c.D2, rvecs, tvecs, flags, criteria);
  cv::Mat E, F;
  k.rms_px = cv::stereoCalibrate(object, left, right, c.M1, c.D1, c.M2, c.D2, size, c.R, c.T, E, F,
                                 flags, criteria);
  c.T = c.T.reshape(1, 3);
  return k;
}

// ---- The procedure ------------------------------------------------------

std::string CrosshairCalibrationOptions::Check() const {
  if (std::string e = fit.Check(); !e.empty()) return "fit." + e;
  return {};
}

CrosshairCalibrationResult CalibrateCrosshair(const Rig& rig,
                                              const std::vector<CrosshairSample>& samples,
                                              const CrosshairCalibrationOptions& options) {
  if (const std::string e = options.Check(); !e.empty())
    throw std::invalid_argument("CrosshairCalibrationOptions: " + e);
  if (const std::string e = rig.Check(); !e.empty()) throw std::invalid_argument("rig: " + e);
  CrosshairCalibrationResult result;
  result.models = FitCrosshairModels(rig, samples, options.fit);
  std::optional<OpenCvCalibration> opencv;
  if (options.model == CrosshairModel::kOpenCv) {
    result.opencv = CalibrateFromKnownPoints(rig, samples);
    opencv = result.opencv->calibration;
  }
  result.rig = RigWithModel(rig, result.models, options.model, opencv);
  if (options.model == CrosshairModel::kOpenCv) {
    // As ReadOpenCvStereoCalib does: the view-angle fields describe camera 2.
    const cv::Mat& m2 = opencv->M2;
    result.rig.hfov_deg = 2.0 * std::atan(0.5 * rig.image_width / m2.at<double>(0, 0)) * kRadToDeg;
    result.rig.vfov_deg = 2.0 * std::atan(0.5 * rig.image_height / m2.at<double>(1, 1)) * kRadToDeg;
  }
  const auto before = MakeStereoGeometry(IdealRig(rig));
  const auto after = MakeStereoGeometry(result.rig);
  result.before = MeasureRelativeErrors(samples, GeometryRanger(*before));
  result.after = MeasureRelativeErrors(samples, GeometryRanger(*after));
  return result;
}

}  // namespace raven::calibration
