#include "raven/calibration/synthetic_chessboard.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numbers>
#include <random>
#include <stdexcept>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/imgproc.hpp>

#include "raven/io/atomic_file.h"
#include "raven/sim/optics.h"

namespace raven::calibration {
namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;

// One camera's sample rays, computed once for every pose.
struct RayTable {
  cv::Point3d centre;
  std::vector<Eigen::Vector3d> directions;  // per sample, rig axes (y up), NaN when undefined
};

RayTable Rays(const sim::SimCamera& camera, int aa) {
  RayTable t;
  t.centre = camera.centre_in_rig_m();
  t.directions.reserve(static_cast<size_t>(camera.width()) * camera.height() * aa * aa);
  for (int y = 0; y < camera.height(); ++y)
    for (int x = 0; x < camera.width(); ++x)
      for (int sy = 0; sy < aa; ++sy)
        for (int sx = 0; sx < aa; ++sx) {
          const cv::Point2d pixel(x - 0.5 + (sx + 0.5) / aa, y - 0.5 + (sy + 0.5) / aa);
          const auto ray = camera.RayAt(pixel);
          t.directions.push_back(ray ? Eigen::Vector3d(ray->x, ray->y, 1.0)
                                     : Eigen::Vector3d::Constant(std::nan("")));
        }
  return t;
}

struct BoardPose {
  Eigen::Matrix3d rotation;  // board axes (u right, v down the board, normal) in rig axes
  Eigen::Vector3d centre;    // rig frame, metres
};

// Grey level of the board at board coordinates (u, v) from its centre,
// metres: squares of the (w + 1) x (h + 1) checkerboard, a white margin of
// one square around it, and the wall behind (outside the board).
double BoardLevel(const SyntheticChessboardOptions& o, double u, double v, bool* on_board) {
  const double squares_w = o.board.width + 1, squares_h = o.board.height + 1;
  const double half_w = 0.5 * squares_w * o.square_m, half_h = 0.5 * squares_h * o.square_m;
  *on_board = std::abs(u) <= half_w + o.square_m && std::abs(v) <= half_h + o.square_m;
  if (!*on_board) return 110.0;
  if (std::abs(u) >= half_w || std::abs(v) >= half_h) return 235.0;
  const int i = static_cast<int>(std::floor((u + half_w) / o.square_m));
  const int j = static_cast<int>(std::floor((v + half_h) / o.square_m));
  return (i + j) % 2 == 0 ? 25.0 : 235.0;
}

cv::Mat Render(const RayTable& rays, const sim::SimCamera& camera, const BoardPose& pose,
               const SyntheticChessboardOptions& o, const sim::CameraEffects& effects,
               std::mt19937_64& rng) {
  cv::Mat level(camera.height(), camera.width(), CV_64F);
  // Plain doubles in the per-sample loop (it runs ~10^5 times per image).
  const Eigen::Matrix3d& r = pose.rotation;
  const double n[3] = {r(0, 2), r(1, 2), r(2, 2)};
  const double c[3] = {rays.centre.x, rays.centre.y, rays.centre.z};
  const double oc[3] = {pose.centre.x() - c[0], pose.centre.y() - c[1], pose.centre.z() - c[2]};
  const double plane = n[0] * oc[0] + n[1] * oc[1] + n[2] * oc[2];
  const int aa = o.aa;
  size_t k = 0;
  for (int y = 0; y < camera.height(); ++y) {
    double* row = level.ptr<double>(y);
    for (int x = 0; x < camera.width(); ++x) {
      double sum = 0;
      for (int s = 0; s < aa * aa; ++s, ++k) {
        const Eigen::Vector3d& d = rays.directions[k];
        const double facing = n[0] * d.x() + n[1] * d.y() + n[2] * d.z();
        double l = 110.0;  // the wall, and rays that miss the board's plane
        if (std::isfinite(facing) && std::abs(facing) > 1e-9) {
          const double t = plane / facing;
          if (t > 0) {
            // Hit point relative to the board centre, in board axes (R^T q).
            const double q[3] = {t * d.x() - oc[0], t * d.y() - oc[1], t * d.z() - oc[2]};
            const double u = r(0, 0) * q[0] + r(1, 0) * q[1] + r(2, 0) * q[2];
            const double v = r(0, 1) * q[0] + r(1, 1) * q[1] + r(2, 1) * q[2];
            bool on_board = false;
            l = BoardLevel(o, u, v, &on_board);
          }
        }
        sum += l;
      }
      row[x] = sum / (aa * aa);
    }
  }
  if (effects.blur_sigma_px > 0)
    cv::GaussianBlur(level, level, cv::Size(0, 0), effects.blur_sigma_px);
  std::normal_distribution<double> noise(0.0, effects.noise_sigma);
  cv::Mat image(level.size(), CV_8UC3);
  for (int y = 0; y < image.rows; ++y)
    for (int x = 0; x < image.cols; ++x)
      image.at<cv::Vec3b>(y, x) = cv::Vec3b::all(cv::saturate_cast<uchar>(
          level.at<double>(y, x) + (effects.noise_sigma > 0 ? noise(rng) : 0.0)));
  return image;
}

// Whether every outer corner of the checkerboard (with its margin) lands
// inside the image with a margin, through this camera.
bool Fits(const sim::SimCamera& camera, const BoardPose& pose, const SyntheticChessboardOptions& o) {
  const double half_w = 0.5 * (o.board.width + 3) * o.square_m;
  const double half_h = 0.5 * (o.board.height + 3) * o.square_m;
  const double margin = 2.0;
  for (double su : {-1.0, 1.0})
    for (double sv : {-1.0, 1.0}) {
      const Eigen::Vector3d p = pose.centre + pose.rotation * Eigen::Vector3d(su * half_w, sv * half_h, 0);
      const auto uv = camera.Project(cv::Point3d(p.x(), p.y(), p.z()));
      if (!uv || uv->x < margin || uv->y < margin || uv->x > camera.width() - 1 - margin ||
          uv->y > camera.height() - 1 - margin)
        return false;
    }
  return true;
}

}  // namespace

std::string SyntheticChessboardOptions::Check() const {
  if (board.width < 2 || board.height < 2 || board.width == board.height || board.width > 32 ||
      board.height > 32)
    return "board: inner corners in [2, 32] per side, not square";
  if (!(square_m > 0 && square_m < 10)) return "square_m: must be in (0, 10) metres";
  if (pairs < 1 || pairs > 99) return "pairs: must be in [1, 99]";
  if (!(min_distance_m > 0 && max_distance_m >= min_distance_m && max_distance_m < 1000))
    return "min_distance_m / max_distance_m: need 0 < min <= max";
  if (!(max_tilt_deg >= 0 && max_tilt_deg < 80)) return "max_tilt_deg: must be in [0, 80)";
  if (aa < 1 || aa > 8) return "aa: must be in [1, 8]";
  return {};
}

SyntheticChessboardResult RenderChessboardPairs(const sim::SimulationOptions& scenario,
                                                const SyntheticChessboardOptions& options,
                                                const std::string& out_dir) {
  if (const std::string e = options.Check(); !e.empty())
    throw std::invalid_argument("SyntheticChessboardOptions: " + e);
  if (const std::string e = scenario.Check(); !e.empty())
    throw std::invalid_argument("scenario: " + e);
  const int w = scenario.width, h = scenario.height;
  const sim::SimCamera left(sim::IntrinsicsFromLens(w, h, scenario.left_lens),
                            scenario.left_misalignment, cv::Point3d(-scenario.baseline_m, 0, 0));
  const sim::SimCamera right(sim::IntrinsicsFromLens(w, h, scenario.right_lens), sim::Misalignment{},
                             cv::Point3d(0, 0, 0));
  const RayTable left_rays = Rays(left, options.aa), right_rays = Rays(right, options.aa);

  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  if (ec) throw std::runtime_error(out_dir + ": cannot create (" + ec.message() + ")");

  std::mt19937_64 rng(options.seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  SyntheticChessboardResult result;
  while (result.pairs < options.pairs) {
    if (++result.poses_tried > 1000 * options.pairs)
      throw std::invalid_argument(
          "RenderChessboardPairs: the board does not fit both images at these distances; use a "
          "smaller square_m or larger distances");
    // A random pose in front of the rig's midpoint, facing it.
    const double z = options.min_distance_m + unit(rng) * (options.max_distance_m - options.min_distance_m);
    const double tilt = options.max_tilt_deg * kDegToRad;
    const Eigen::Matrix3d rotation =
        (Eigen::AngleAxisd((2 * unit(rng) - 1) * tilt, Eigen::Vector3d::UnitY()) *
         Eigen::AngleAxisd((2 * unit(rng) - 1) * tilt, Eigen::Vector3d::UnitX()) *
         Eigen::AngleAxisd((2 * unit(rng) - 1) * 10.0 * kDegToRad, Eigen::Vector3d::UnitZ()))
            .toRotationMatrix() *
        // Board axes: u right, v down the board (image rows), normal away from the rig.
        (Eigen::Matrix3d() << 1, 0, 0, 0, -1, 0, 0, 0, -1).finished();
    const double spread_x = 0.25 * z, spread_y = 0.18 * z;
    const BoardPose pose{rotation,
                         Eigen::Vector3d(-0.5 * scenario.baseline_m + (2 * unit(rng) - 1) * spread_x,
                                         (2 * unit(rng) - 1) * spread_y, z)};
    if (!Fits(left, pose, options) || !Fits(right, pose, options)) continue;
    ++result.pairs;
    char name[32];
    std::snprintf(name, sizeof(name), "%02d.png", result.pairs);
    const std::filesystem::path dir(out_dir);
    WriteImageAtomically(dir / ("left" + std::string(name)),
                         Render(left_rays, left, pose, options, scenario.left_effects, rng));
    WriteImageAtomically(dir / ("right" + std::string(name)),
                         Render(right_rays, right, pose, options, scenario.right_effects, rng));
  }
  return result;
}

}  // namespace raven::calibration
