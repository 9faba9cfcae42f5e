#include "raven/calibration/chessboard_calibration.h"
#include "raven/source/image_file.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <numbers>
#include <stdexcept>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace raven::calibration {
namespace {

constexpr double kRadToDeg = 180.0 / std::numbers::pi;

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// "left07.jpg" -> ("left", "07"); empty side when the name is not ours.
std::pair<std::string, std::string> SideAndKey(const std::filesystem::path& p) {
  const std::string ext = Lower(p.extension().string());
  if (ext != ".png" && ext != ".jpg" && ext != ".jpeg") return {};
  const std::string stem = p.stem().string();
  const std::string lower = Lower(stem);
  std::string side;
  if (lower.rfind("left", 0) == 0) side = "left";
  else if (lower.rfind("right", 0) == 0) side = "right";
  else return {};
  std::string digits;
  for (char c : stem.substr(side.size()))
    if (std::isdigit(static_cast<unsigned char>(c))) digits += c;
  return {side, digits};
}

int DistortionFlags(DistortionModel model) {
  switch (model) {
    case DistortionModel::kRadial:
      return cv::CALIB_ZERO_TANGENT_DIST | cv::CALIB_FIX_K3;
    case DistortionModel::kRadialTangential:
      return 0;
    case DistortionModel::kRational:
      return cv::CALIB_RATIONAL_MODEL;
  }
  return 0;
}

const cv::TermCriteria kCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 200, 1e-10);
// cv::undistortPoints' default 5 fixed-point steps stop short of the
// solution near distorted corners; iterate to convergence.
const cv::TermCriteria kUndistort(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 200, 1e-12);

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

struct Fit {
  cv::Mat M1, D1, M2, D2, R, T, E, F, per_view;
  double rms = 0, rms_left = 0, rms_right = 0;
};

Fit Calibrate(const std::vector<std::vector<cv::Point3f>>& object,
              const std::vector<std::vector<cv::Point2f>>& left,
              const std::vector<std::vector<cv::Point2f>>& right, cv::Size size,
              const ChessboardOptions& options) {
  Fit f;
  const int model = DistortionFlags(options.distortion);
  std::vector<cv::Mat> rvecs, tvecs;
  // Each camera on its own first: its own focal lengths and distortion.
  f.rms_left = cv::calibrateCamera(object, left, size, f.M1, f.D1, rvecs, tvecs, model, kCriteria);
  f.rms_right = cv::calibrateCamera(object, right, size, f.M2, f.D2, rvecs, tvecs, model, kCriteria);
  const int stereo = model | (options.refine_intrinsics ? cv::CALIB_USE_INTRINSIC_GUESS
                                                        : cv::CALIB_FIX_INTRINSIC);
  f.rms = cv::stereoCalibrate(object, left, right, f.M1, f.D1, f.M2, f.D2, size, f.R, f.T, f.E, f.F,
                              f.per_view, stereo, kCriteria);
  return f;
}

}  // namespace

ChessboardImageList ListChessboardPairs(const std::string& dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw std::runtime_error(dir + ": not a folder");
  std::map<std::string, std::vector<std::string>> left, right;
  ChessboardImageList list;
  fs::directory_iterator it(dir, ec), end;
  if (ec) throw std::runtime_error(dir + ": cannot list (" + ec.message() + ")");
  for (; it != end; it.increment(ec)) {
    if (ec) throw std::runtime_error(dir + ": cannot list (" + ec.message() + ")");
    if (!it->is_regular_file(ec)) continue;
    const auto [side, key] = SideAndKey(it->path());
    if (side.empty()) continue;
    (side == "left" ? left : right)[key].push_back(it->path().string());
  }
  for (auto& [key, files] : left) {
    const auto r = right.find(key);
    if (files.size() == 1 && r != right.end() && r->second.size() == 1) {
      list.pairs.push_back({key, files[0], r->second[0]});
    } else {
      for (const std::string& f : files) list.unpaired.push_back(f);
      if (r != right.end())
        for (const std::string& f : r->second) list.unpaired.push_back(f);
    }
  }
  for (auto& [key, files] : right)
    if (!left.count(key))
      for (const std::string& f : files) list.unpaired.push_back(f);
  // Numeric order of the keys ("2" before "10"), ties by text.
  std::sort(list.pairs.begin(), list.pairs.end(), [](const auto& a, const auto& b) {
    const std::string x = a.key.empty() ? "0" : a.key, y = b.key.empty() ? "0" : b.key;
    const size_t xs = x.find_first_not_of('0'), ys = y.find_first_not_of('0');
    const std::string xt = xs == std::string::npos ? "0" : x.substr(xs);
    const std::string yt = ys == std::string::npos ? "0" : y.substr(ys);
    if (xt.size() != yt.size()) return xt.size() < yt.size();
    if (xt != yt) return xt < yt;
    return a.key < b.key;
  });
  std::sort(list.unpaired.begin(), list.unpaired.end());
  if (list.pairs.empty())
    throw std::runtime_error(dir + ": no left*/right* image pairs (png, jpg) with matching digits");
  return list;
}

const char* ToString(DistortionModel model) {
  switch (model) {
    case DistortionModel::kRadial: return "radial";
    case DistortionModel::kRadialTangential: return "radial-tangential";
    case DistortionModel::kRational: return "rational";
  }
  return "unknown";
}

std::string ChessboardOptions::Check() const {
  if (board.width < 2 || board.height < 2 || board.width > 64 || board.height > 64)
    return "board: inner corners must be in [2, 64] on each side";
  if (board.width == board.height) return "board: must not be square (its orientation would be ambiguous)";
  if (!(square_m > 0 && square_m < 1e6)) return "square_m: must be > 0";
  if (!(subpix_window_fraction > 0 && subpix_window_fraction <= 1))
    return "subpix_window_fraction: must be in (0, 1]";
  if (min_subpix_half_window_px < 1 || max_subpix_half_window_px < min_subpix_half_window_px ||
      max_subpix_half_window_px > 64)
    return "max_subpix_half_window_px / min_subpix_half_window_px: need 1 <= min <= max <= 64";
  if (!(outlier_factor == 0 || outlier_factor >= 1)) return "outlier_factor: must be 0 or >= 1";
  if (min_pairs < 2) return "min_pairs: must be >= 2";
  if (!(rectify_alpha == -1.0 || (rectify_alpha >= 0.0 && rectify_alpha <= 1.0)))
    return "rectify_alpha: must be -1 or in [0, 1]";
  return {};
}

std::optional<std::vector<cv::Point2f>> FindChessboard(const cv::Mat& gray,
                                                       const ChessboardOptions& options) {
  if (const std::string e = options.Check(); !e.empty())
    throw std::invalid_argument("ChessboardOptions: " + e);
  if (gray.empty() || gray.type() != CV_8UC1)
    throw std::invalid_argument("FindChessboard: expected a non-empty CV_8UC1 image");
  std::vector<cv::Point2f> corners;
  bool found = false;
  for (int scale = 1; scale <= 2 && !found; ++scale) {
    cv::Mat image = gray;
    if (scale > 1) cv::resize(gray, image, cv::Size(), scale, scale, cv::INTER_LINEAR);
    found = cv::findChessboardCorners(image, options.board, corners,
                                      cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE);
    if (found && scale > 1)
      for (cv::Point2f& c : corners) c *= 1.0f / scale;
  }
  if (!found) return std::nullopt;
  // The subpixel window from the board as imaged: its smallest spacing.
  double spacing = std::numeric_limits<double>::infinity();
  const int w = options.board.width, h = options.board.height;
  for (int r = 0; r < h; ++r) {
    for (int c = 0; c < w; ++c) {
      const cv::Point2f& p = corners[r * w + c];
      if (c + 1 < w) spacing = std::min(spacing, static_cast<double>(cv::norm(p - corners[r * w + c + 1])));
      if (r + 1 < h) spacing = std::min(spacing, static_cast<double>(cv::norm(p - corners[(r + 1) * w + c])));
    }
  }
  const int half = std::clamp(static_cast<int>(std::lround(options.subpix_window_fraction * spacing)),
                              options.min_subpix_half_window_px, options.max_subpix_half_window_px);
  cv::cornerSubPix(gray, corners, cv::Size(half, half), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, 1e-3));
  return corners;
}

ChessboardResult CalibrateChessboard(const ChessboardImageList& images,
                                     const ChessboardOptions& options) {
  if (const std::string e = options.Check(); !e.empty())
    throw std::invalid_argument("ChessboardOptions: " + e);
  ChessboardResult result;
  cv::Size size;
  std::vector<std::vector<cv::Point2f>> left, right;
  std::vector<int> report_index;  // result.pairs index of each found pair
  for (const ChessboardPairFiles& files : images.pairs) {
    ChessboardPairReport pair;
    pair.key = files.key;
    pair.left = files.left;
    pair.right = files.right;
    cv::Mat gray[2];
    for (int k = 0; k < 2; ++k) {
      const std::string& path = k == 0 ? files.left : files.right;
      // The declared size is checked before decoding (image_file.h).
      cv::cvtColor(ReadImageFileChecked(path), gray[k], cv::COLOR_BGR2GRAY);
      if (size.area() == 0) size = gray[k].size();
      if (gray[k].size() != size)
        throw std::runtime_error(path + ": " + std::to_string(gray[k].cols) + "x" +
                                 std::to_string(gray[k].rows) + ", but the first image is " +
                                 std::to_string(size.width) + "x" + std::to_string(size.height));
    }
    const auto l = FindChessboard(gray[0], options);
    const auto r = l ? FindChessboard(gray[1], options) : std::nullopt;
    if (!l || !r) {
      pair.reason = std::string("board not found in the ") + (!l ? "left" : "right") + " image";
    } else {
      pair.found = true;
      left.push_back(*l);
      right.push_back(*r);
      report_index.push_back(static_cast<int>(result.pairs.size()));
    }
    result.pairs.push_back(pair);
  }
  result.pairs_found = static_cast<int>(left.size());
  if (result.pairs_found < options.min_pairs)
    throw std::runtime_error("chessboard " + std::to_string(options.board.width) + "x" +
                             std::to_string(options.board.height) + " found in " +
                             std::to_string(result.pairs_found) + " of " +
                             std::to_string(images.pairs.size()) + " pairs, need at least " +
                             std::to_string(options.min_pairs));

  std::vector<cv::Point3f> board_points;
  for (int r = 0; r < options.board.height; ++r)
    for (int c = 0; c < options.board.width; ++c)
      board_points.emplace_back(static_cast<float>(c * options.square_m),
                                static_cast<float>(r * options.square_m), 0.0f);

  std::vector<int> used(left.size());
  for (size_t i = 0; i < used.size(); ++i) used[i] = static_cast<int>(i);
  Fit fit;
  for (int round = 0; round < 2; ++round) {
    std::vector<std::vector<cv::Point3f>> object(used.size(), board_points);
    std::vector<std::vector<cv::Point2f>> l, r;
    for (int i : used) {
      l.push_back(left[i]);
      r.push_back(right[i]);
    }
    fit = Calibrate(object, l, r, size, options);
    for (size_t k = 0; k < used.size(); ++k) {
      ChessboardPairReport& pair = result.pairs[report_index[used[k]]];
      pair.rms_left_px = fit.per_view.at<double>(static_cast<int>(k), 0);
      pair.rms_right_px = fit.per_view.at<double>(static_cast<int>(k), 1);
    }
    if (round == 1 || options.outlier_factor == 0) break;
    std::vector<double> view_rms;
    for (size_t k = 0; k < used.size(); ++k)
      view_rms.push_back(std::hypot(fit.per_view.at<double>(static_cast<int>(k), 0),
                                    fit.per_view.at<double>(static_cast<int>(k), 1)));
    const double limit = options.outlier_factor * Median(view_rms);
    std::vector<int> kept;
    for (size_t k = 0; k < used.size(); ++k) {
      if (view_rms[k] <= limit) {
        kept.push_back(used[k]);
      } else {
        result.pairs[report_index[used[k]]].reason =
            "outlier: per-view RMS " + std::to_string(view_rms[k] / std::sqrt(2.0)) +
            " px, more than outlier_factor x the median";
      }
    }
    if (kept.size() == used.size() || static_cast<int>(kept.size()) < options.min_pairs) {
      for (size_t k = 0; k < used.size(); ++k) result.pairs[report_index[used[k]]].reason.clear();
      break;
    }
    used = kept;
  }
  for (int i : used) result.pairs[report_index[i]].used = true;
  result.pairs_used = static_cast<int>(used.size());
  result.rms_px = fit.rms;
  result.rms_left_px = fit.rms_left;
  result.rms_right_px = fit.rms_right;

  // Rectify as the pipeline does and measure the row disagreement.
  cv::Mat R1, R2, P1, P2, Q;
  cv::stereoRectify(fit.M1, fit.D1, fit.M2, fit.D2, size, fit.R, fit.T, R1, R2, P1, P2, Q,
                    cv::CALIB_ZERO_DISPARITY, options.rectify_alpha, size);
  double row_sum = 0, sample_sum = 0;
  int points = 0;
  for (int i : used) {
    std::vector<cv::Point2f> lr, rr, lu, ru;
    cv::undistortPoints(left[i], lr, fit.M1, fit.D1, R1, P1, kUndistort);
    cv::undistortPoints(right[i], rr, fit.M2, fit.D2, R2, P2, kUndistort);
    double pair_sum = 0;
    for (size_t k = 0; k < lr.size(); ++k) pair_sum += std::abs(lr[k].y - rr[k].y);
    result.pairs[report_index[i]].epipolar_px = pair_sum / lr.size();
    row_sum += pair_sum;
    // OpenCV stereo_calib's measure: undistorted (not rectified) points and
    // the epipolar lines of F, both distances summed per corner.
    cv::undistortPoints(left[i], lu, fit.M1, fit.D1, cv::noArray(), fit.M1, kUndistort);
    cv::undistortPoints(right[i], ru, fit.M2, fit.D2, cv::noArray(), fit.M2, kUndistort);
    std::vector<cv::Vec3f> lines_from_left, lines_from_right;
    cv::computeCorrespondEpilines(lu, 1, fit.F, lines_from_left);
    cv::computeCorrespondEpilines(ru, 2, fit.F, lines_from_right);
    for (size_t k = 0; k < lu.size(); ++k) {
      const cv::Vec3f& a = lines_from_right[k];  // in the left image
      const cv::Vec3f& b = lines_from_left[k];   // in the right image
      sample_sum += std::abs(lu[k].x * a[0] + lu[k].y * a[1] + a[2]) +
                    std::abs(ru[k].x * b[0] + ru[k].y * b[1] + b[2]);
    }
    points += static_cast<int>(lr.size());
  }
  result.epipolar_px = row_sum / points;
  result.sample_epipolar_px = sample_sum / points;

  Rig& rig = result.rig;
  rig.image_width = size.width;
  rig.image_height = size.height;
  OpenCvCalibration c;
  c.M1 = fit.M1;
  c.D1 = fit.D1;
  c.M2 = fit.M2;
  c.D2 = fit.D2;
  c.R = fit.R;
  c.T = fit.T.reshape(1, 3);
  rig.calibration = c;
  rig.baseline_m = cv::norm(c.T);
  // As ReadOpenCvStereoCalib: the view-angle fields describe camera 2.
  rig.hfov_deg = 2.0 * std::atan(0.5 * size.width / c.M2.at<double>(0, 0)) * kRadToDeg;
  rig.vfov_deg = 2.0 * std::atan(0.5 * size.height / c.M2.at<double>(1, 1)) * kRadToDeg;
  if (const std::string e = rig.Check(); !e.empty())
    throw std::runtime_error("the chessboard calibration is not a usable rig: " + e);
  return result;
}

}  // namespace raven::calibration
