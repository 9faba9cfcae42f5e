// Small synthetic drives with known answers for the evaluator's tests: a
// pinhole camera at the thesis's 160x120, targets approaching at constant
// speed, clutter at the side. Built here rather than taken from the
// simulator so that every number in the tests can be worked out by hand.
#pragma once

#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <string>
#include <vector>

#include "raven/io/records.h"

namespace raven::eval::testing {

// Focal length for 160 px across a 57 degree view (the thesis cameras):
// 80 / tan(28.5 deg) = 147.3 px; rounded for readable numbers.
constexpr double kFocalPx = 147.0;
constexpr double kBaselineM = 0.5;
constexpr double kCx = 79.5, kCy = 59.5;

struct SyntheticObject {
  std::string id;
  std::string label;
  double x_m = 0, y_m = 0;          // lateral and vertical position of the centre
  double width_m = 1, height_m = 1;
  double z_first_m = 40, z_last_m = 5;  // depth in the first and last frame it is present
  int64_t first_frame = 0, last_frame = 39;
};

// The truth object of a rectangle of the given size centred at (x, y, z).
inline TruthObject Project(const std::string& id, const std::string& label, double x, double y,
                           double z, double width_m, double height_m) {
  TruthObject o;
  o.id = id;
  o.label = label;
  const double w_px = kFocalPx * width_m / z, h_px = kFocalPx * height_m / z;
  const double u = kCx + kFocalPx * x / z, v = kCy - kFocalPx * y / z;
  o.bbox = BoxPx{u - w_px / 2, v - h_px / 2, w_px, h_px};
  o.position_m = {x, y, z};
  o.size_m = {width_m, height_m};
  o.disparity_px = kFocalPx * kBaselineM / z;
  return o;
}

// Frames 0 .. frames-1; each object present in [first_frame, last_frame],
// its depth linear in the frame number.
inline std::vector<TruthFrame> MakeTruth(int frames, const std::vector<SyntheticObject>& objects) {
  std::vector<TruthFrame> truth;
  for (int64_t f = 0; f < frames; ++f) {
    TruthFrame frame;
    frame.frame = f;
    for (const SyntheticObject& s : objects) {
      if (f < s.first_frame || f > s.last_frame) continue;
      const double t = s.last_frame > s.first_frame
                           ? static_cast<double>(f - s.first_frame) / static_cast<double>(s.last_frame - s.first_frame)
                           : 0.0;
      const double z = s.z_first_m + t * (s.z_last_m - s.z_first_m);
      frame.objects.push_back(Project(s.id, s.label, s.x_m, s.y_m, z, s.width_m, s.height_m));
    }
    truth.push_back(std::move(frame));
  }
  return truth;
}

// A drive of 40 frames: a stop sign (right) and a vehicle (left) approaching,
// a yield sign (left, high) that comes and goes (frames 8-30), and a tree
// (clutter) far to the left. No two boxes overlap in any frame.
inline std::vector<TruthFrame> StandardDrive() {
  return MakeTruth(40, {
                           {"stop-1", "stop", 2.5, 0.6, 0.75, 0.75, 40, 5, 0, 39},
                           {"vehicle-1", "vehicle", -1.5, -0.5, 1.8, 1.5, 30, 8, 0, 39},
                           {"yield-1", "yield", -4.0, 1.0, 0.9, 0.8, 35, 12, 8, 30},
                           {"tree-1", "tree", -20.0, 2.0, 3.0, 5.0, 60, 25, 0, 39},
                       });
}

// A truth object as the perfect pipeline would report it.
inline Detection AsDetection(const TruthObject& o) {
  Detection d;
  d.bbox = o.bbox;
  d.disparity_px = o.disparity_px;
  d.position_m = o.position_m;
  d.size_m = o.size_m;
  d.label = o.label;
  d.label_score = 1;
  d.score = 1;
  return d;
}

// Every truth frame turned into a detections frame, each object passed
// through change (identity by default).
inline std::vector<DetectionFrame> AsDetections(
    const std::vector<TruthFrame>& truth,
    const std::function<void(Detection&)>& change = [](Detection&) {}) {
  std::vector<DetectionFrame> out;
  for (const TruthFrame& t : truth) {
    DetectionFrame d;
    d.frame = t.frame;
    d.latency_ms = 0.5;
    for (const TruthObject& o : t.objects) {
      Detection det = AsDetection(o);
      change(det);
      d.objects.push_back(det);
    }
    out.push_back(std::move(d));
  }
  return out;
}

// A fresh folder under the system temp folder, removed afterwards.
class ScratchDir {
 public:
  explicit ScratchDir(const std::string& name) {
    static int counter = 0;
    path_ = std::filesystem::temp_directory_path() /
            ("raven_eval_test_" + std::to_string(::getpid()) + "_" + std::to_string(counter++) + "_" + name);
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~ScratchDir() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

inline std::string ReadAll(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// True when the file starts with the 8-byte PNG signature.
inline bool HasPngSignature(const std::filesystem::path& path) {
  static const unsigned char kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  const std::string bytes = ReadAll(path);
  if (bytes.size() < 8) return false;
  for (int i = 0; i < 8; ++i)
    if (static_cast<unsigned char>(bytes[static_cast<size_t>(i)]) != kSignature[i]) return false;
  return true;
}

}  // namespace raven::eval::testing
