// Synthetic cross-hair data with known answers: crosses rendered at exact
// subpixel centres, and target sets projected through known camera models.
#pragma once

#include <cmath>
#include <random>
#include <vector>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "raven/calibration/crosshair_calibration.h"
#include "raven/core/view_angle_model.h"

namespace raven::calibration::testing {

struct CrossImage {
  cv::Size size{160, 120};
  cv::Point2d centre{80.3, 60.7};  // exact cross centre, pixel-centre convention
  double arm_px = 8;               // half-length of each bar, pixels
  double bar_px = 2.5;             // bar width, pixels
  double card_px = 12;             // half-side of the white card, pixels
  double roll_deg = 0;             // rotation of the cross (camera roll)
  double noise_sigma = 2.0;        // grey levels
  double blur_sigma_px = 0.5;      // optical blur (the simulator's raven cameras: 0.5-0.6)
  bool stand = true;               // a dark stand below the card (as the simulator's)
  uint32_t seed = 1;
};

// Area coverage of [lo, hi] by the pixel [centre - 1/2, centre + 1/2].
inline double Overlap(double centre, double lo, double hi) {
  return std::max(0.0, std::min(centre + 0.5, hi) - std::max(centre - 0.5, lo));
}

// Renders a dark cross on a light card on a mid-grey wall, then optical
// blur and Gaussian noise; BGR. Without roll every pixel's coverage of the
// card, the bars and the stand is exact (products of 1-D overlaps), so the
// cross centre is known exactly; with roll, 16 x 16 samples per pixel.
inline cv::Mat RenderCross(const CrossImage& c) {
  cv::Mat level(c.size, CV_64F);
  const double cr = std::cos(c.roll_deg * M_PI / 180), sr = std::sin(c.roll_deg * M_PI / 180);
  constexpr double kWall = 120, kCard = 235, kInk = 30, kStand = 50;
  const double h = 0.5 * c.bar_px;
  for (int y = 0; y < c.size.height; ++y) {
    for (int x = 0; x < c.size.width; ++x) {
      double v = 0;
      if (c.roll_deg == 0) {
        const double px = x - c.centre.x, py = y - c.centre.y;
        auto area = [&](double x0, double x1, double y0, double y1) {
          return Overlap(px, x0, x1) * Overlap(py, y0, y1);
        };
        const double card = area(-c.card_px, c.card_px, -c.card_px, c.card_px);
        const double vertical = area(-h, h, -c.arm_px, c.arm_px);
        const double horizontal = area(-c.arm_px, c.arm_px, -h, h);
        const double crossing = area(-h, h, -h, h);
        const double bars = vertical + horizontal - crossing;
        const double stand = c.stand ? area(-1.2, 1.2, c.card_px, 1e9) : 0.0;
        v = kWall * (1 - card - stand) + kCard * (card - bars) + kInk * bars + kStand * stand;
      } else {
        constexpr int kSub = 16;
        for (int sy = 0; sy < kSub; ++sy) {
          for (int sx = 0; sx < kSub; ++sx) {
            const double px = x - 0.5 + (sx + 0.5) / kSub - c.centre.x;
            const double py = y - 0.5 + (sy + 0.5) / kSub - c.centre.y;
            const double a = cr * px + sr * py, b = -sr * px + cr * py;
            double l = kWall;
            if (std::abs(a) <= c.card_px && std::abs(b) <= c.card_px) l = kCard;
            if ((std::abs(a) <= h && std::abs(b) <= c.arm_px) ||
                (std::abs(b) <= h && std::abs(a) <= c.arm_px))
              l = kInk;
            if (c.stand && b > c.card_px && std::abs(a) <= 1.2) l = kStand;
            v += l;
          }
        }
        v /= kSub * kSub;
      }
      level.at<double>(y, x) = v;
    }
  }
  if (c.blur_sigma_px > 0) cv::GaussianBlur(level, level, cv::Size(0, 0), c.blur_sigma_px);
  std::mt19937 rng(c.seed);
  std::normal_distribution<double> noise(0.0, c.noise_sigma);
  cv::Mat image(c.size, CV_8UC3);
  for (int y = 0; y < c.size.height; ++y)
    for (int x = 0; x < c.size.width; ++x)
      image.at<cv::Vec3b>(y, x) =
          cv::Vec3b::all(cv::saturate_cast<uchar>(level.at<double>(y, x) + noise(rng)));
  return image;
}

// The thesis's 3 horizontal x 4 depths x 5 heights target positions (4.5),
// spread over most of a 55 x 40 degree view shared by both cameras.
inline std::vector<Eigen::Vector3d> ThesisTargetGrid(double baseline_m = 0.5) {
  std::vector<Eigen::Vector3d> points;
  const double tan_h = std::tan(27.5 * M_PI / 180), tan_v = std::tan(20.0 * M_PI / 180);
  for (int h = 0; h < 3; ++h)
    for (double z : {1.5, 2.0, 2.5, 3.0})
      for (int k = 0; k < 5; ++k) {
        const double half_overlap = z * tan_h - 0.5 * baseline_m;
        points.emplace_back(-0.5 * baseline_m + (h - 1) * 0.6 * half_overlap,
                            (k - 2) * 0.5 * 0.65 * z * tan_v, z);
      }
  return points;
}

// Targets seen through a view-angle model: each sample's pixels are the
// model's exact projections.
inline std::vector<CrosshairSample> SamplesFromModel(const Rig& rig,
                                                     const std::vector<Eigen::Vector3d>& points) {
  const ViewAngleModel model(rig);
  std::vector<CrosshairSample> samples;
  int frame = 0;
  for (const Eigen::Vector3d& p : points) {
    const auto q = model.Project(p);
    if (!q) continue;
    CrosshairSample s;
    s.frame = frame++;
    s.id = "crosshair-" + std::to_string(s.frame + 1);
    s.position_m = p;
    s.right_px = {q->u_right, q->v_right};
    s.left_px = {q->u_left, q->v_left};
    samples.push_back(s);
  }
  return samples;
}

// Targets seen through two OpenCV cameras with parallel axes (left at
// x = -baseline), each with its own camera matrix and distortion.
inline std::vector<CrosshairSample> SamplesFromOpenCv(const cv::Matx33d& k, const cv::Mat& d,
                                                      double baseline_m,
                                                      const std::vector<Eigen::Vector3d>& points) {
  std::vector<cv::Point3d> object;
  for (const Eigen::Vector3d& p : points) object.emplace_back(p.x(), -p.y(), p.z());
  std::vector<cv::Point2d> right, left;
  cv::projectPoints(object, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), k, d, right);
  cv::projectPoints(object, cv::Vec3d(0, 0, 0), cv::Vec3d(baseline_m, 0, 0), k, d, left);
  std::vector<CrosshairSample> samples;
  for (size_t i = 0; i < points.size(); ++i) {
    CrosshairSample s;
    s.frame = static_cast<int64_t>(i);
    s.position_m = points[i];
    s.right_px = right[i];
    s.left_px = left[i];
    samples.push_back(s);
  }
  return samples;
}

}  // namespace raven::calibration::testing
