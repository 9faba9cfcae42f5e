#include "raven/dense/dense_outputs.h"

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <mutex>
#include <array>
#include <string>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "raven/io/atomic_file.h"

namespace raven::dense {
namespace {

// The 256 colours of an OpenCV colour map, made on first use (per map) so
// that colouring a frame allocates nothing.
const std::array<cv::Vec3b, 256>& ColourTable(int colormap) {
  static std::mutex mutex;
  static std::map<int, std::array<cv::Vec3b, 256>> tables;
  std::lock_guard<std::mutex> lock(mutex);
  auto it = tables.find(colormap);
  if (it == tables.end()) {
    cv::Mat ramp(1, 256, CV_8UC1), table;
    for (int i = 0; i < 256; ++i) ramp.at<uint8_t>(0, i) = static_cast<uint8_t>(i);
    try {
      cv::applyColorMap(ramp, table, colormap);
    } catch (const cv::Exception&) {
      throw std::invalid_argument("ColouriseDisparity: unknown colour map " + std::to_string(colormap));
    }
    std::array<cv::Vec3b, 256> colours;
    for (int i = 0; i < 256; ++i) colours[i] = table.at<cv::Vec3b>(0, i);
    it = tables.emplace(colormap, colours).first;
  }
  return it->second;
}

}  // namespace

void ColouriseDisparity(const cv::Mat& disparity, const ColouriseOptions& options, cv::Mat& out) {
  if (disparity.type() != CV_32FC1) throw std::invalid_argument("ColouriseDisparity: disparity must be CV_32FC1");
  double lo = options.min_disparity_px, hi = options.max_disparity_px;
  if (hi <= lo) {
    lo = std::numeric_limits<double>::infinity();
    hi = -lo;
    for (int y = 0; y < disparity.rows; ++y) {
      const float* d = disparity.ptr<float>(y);
      for (int x = 0; x < disparity.cols; ++x)
        if (std::isfinite(d[x])) {
          lo = std::min<double>(lo, d[x]);
          hi = std::max<double>(hi, d[x]);
        }
    }
    if (!(hi > lo)) {
      lo = std::isfinite(lo) ? lo : 0.0;
      hi = lo + 1.0;
    }
  }
  out.create(disparity.size(), CV_8UC3);
  const double scale = 255.0 / (hi - lo);
  const std::array<cv::Vec3b, 256>& colours = ColourTable(options.colormap);
  for (int y = 0; y < disparity.rows; ++y) {
    const float* d = disparity.ptr<float>(y);
    cv::Vec3b* o = out.ptr<cv::Vec3b>(y);
    for (int x = 0; x < disparity.cols; ++x) {
      if (!std::isfinite(d[x])) {
        o[x] = options.unknown_bgr;
        continue;
      }
      const double v = std::clamp((d[x] - lo) * scale, 0.0, 255.0);
      o[x] = colours[static_cast<int>(std::lround(v))];
    }
  }
}

ColouriseOptions ColouriseForRange(const DenseOptions& options) {
  ColouriseOptions colour;
  colour.min_disparity_px = options.min_disparity;
  // A one-value range still needs max > min, or the automatic range would
  // take over.
  colour.max_disparity_px = std::max(options.max_disparity, options.min_disparity + 1);
  return colour;
}

DenseDepthView::DenseDepthView(const DenseOptions& options) : DenseDepthView(options, ColouriseForRange(options)) {}

DenseDepthView::DenseDepthView(const DenseOptions& options, const ColouriseOptions& colour)
    : matcher_(options), colour_(colour) {
  ColourTable(colour_.colormap);  // an unknown colour map fails here, not on the first frame
}

const cv::Mat& DenseDepthView::Update(const cv::Mat& left, const cv::Mat& right) {
  matcher_.Compute(left, right, result_);
  const auto start = std::chrono::steady_clock::now();
  ColouriseDisparity(result_.disparity_px, colour_, view_);
  colour_ms_ = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return view_;
}

double DenseFocalLengthPx(const Rig& rig, int image_width) {
  if (const std::string e = rig.Check(); !e.empty()) throw std::invalid_argument("rig: " + e);
  if (image_width < 1) throw std::invalid_argument("DenseFocalLengthPx: image width must be >= 1");
  const double rig_focal = rig.calibration
                               ? rig.calibration->M2.at<double>(0, 0)
                               : 0.5 * rig.image_width / std::tan(0.5 * rig.hfov_deg * std::numbers::pi / 180.0);
  return rig_focal * image_width / rig.image_width;
}

void DisparityToDepth(const cv::Mat& disparity, double focal_px, double baseline_m, cv::Mat& depth) {
  if (disparity.type() != CV_32FC1) throw std::invalid_argument("DisparityToDepth: disparity must be CV_32FC1");
  if (!(focal_px > 0) || !(baseline_m > 0))
    throw std::invalid_argument("DisparityToDepth: focal length and baseline must be > 0");
  depth.create(disparity.size(), CV_32FC1);
  const float fb = static_cast<float>(focal_px * baseline_m);
  for (int y = 0; y < disparity.rows; ++y) {
    const float* d = disparity.ptr<float>(y);
    float* z = depth.ptr<float>(y);
    for (int x = 0; x < disparity.cols; ++x)
      z[x] = std::isfinite(d[x]) && d[x] > 0 ? fb / d[x] : std::numeric_limits<float>::infinity();
  }
}

PointCloudStats WritePointCloudPly(const std::filesystem::path& path, const cv::Mat& disparity,
                                   const cv::Mat& colour, double focal_px, double baseline_m, double cx, double cy,
                                   double max_depth_m) {
  if (disparity.type() != CV_32FC1) throw std::invalid_argument("WritePointCloudPly: disparity must be CV_32FC1");
  if (colour.size() != disparity.size() || (colour.type() != CV_8UC3 && colour.type() != CV_8UC1))
    throw std::invalid_argument("WritePointCloudPly: colour image must be CV_8UC3 or CV_8UC1, the disparity's size");
  if (!(focal_px > 0) || !(baseline_m > 0))
    throw std::invalid_argument("WritePointCloudPly: focal length and baseline must be > 0");
  if (cx < 0) cx = 0.5 * (disparity.cols - 1);
  if (cy < 0) cy = 0.5 * (disparity.rows - 1);
  // Vertex records: 3 floats + 3 bytes, packed (15 bytes), little-endian.
  constexpr size_t kRecord = 3 * sizeof(float) + 3;
  std::vector<char> body;
  body.reserve(static_cast<size_t>(disparity.total()) * kRecord);
  PointCloudStats stats;
  for (int y = 0; y < disparity.rows; ++y) {
    const float* d = disparity.ptr<float>(y);
    for (int x = 0; x < disparity.cols; ++x) {
      if (!std::isfinite(d[x]) || d[x] <= 0) continue;
      const double z = focal_px * baseline_m / d[x];
      if (max_depth_m > 0 && z > max_depth_m) continue;
      const float xyz[3] = {static_cast<float>((x - d[x] - cx) * z / focal_px),
                            static_cast<float>(-(y - cy) * z / focal_px), static_cast<float>(z)};
      uint8_t rgb[3];
      if (colour.type() == CV_8UC3) {
        const cv::Vec3b bgr = colour.at<cv::Vec3b>(y, x);
        rgb[0] = bgr[2];
        rgb[1] = bgr[1];
        rgb[2] = bgr[0];
      } else {
        rgb[0] = rgb[1] = rgb[2] = colour.at<uint8_t>(y, x);
      }
      char record[kRecord];
      std::memcpy(record, xyz, sizeof(xyz));  // x86-64 and ARM Linux are little-endian
      std::memcpy(record + sizeof(xyz), rgb, 3);
      body.insert(body.end(), record, record + kRecord);
      ++stats.points;
    }
  }
  static_assert(std::endian::native == std::endian::little, "PLY writer assumes a little-endian host");
  std::ostringstream header;
  header << "ply\nformat binary_little_endian 1.0\n"
         << "comment RavenVision dense point cloud; frame: origin at the right camera, x right, y up, z forward, metres\n"
         << "element vertex " << stats.points << "\n"
         << "property float x\nproperty float y\nproperty float z\n"
         << "property uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n";
  AtomicFile file(path, std::ios::binary);
  const std::string h = header.str();
  file.stream().write(h.data(), static_cast<std::streamsize>(h.size()));
  file.stream().write(body.data(), static_cast<std::streamsize>(body.size()));
  file.Commit();
  return stats;
}

}  // namespace raven::dense
