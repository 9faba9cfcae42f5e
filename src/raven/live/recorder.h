// Recording the raw pairs of a run (raven run --record DIR) as a CONTRACT
// sequence folder, for later replay (`raven run --sequence DIR`, `raven
// view`) and calibration (`raven calibrate crosshair`):
//   DIR/rig.yml, DIR/left/000000.png ..., DIR/right/000000.png ...
// Frames are numbered 0, 1, 2 ... in recording order (pairing is by file
// name). Every image is written to a temporary name and renamed, right
// after left, so a run stopped at any moment leaves only complete pairs (at
// worst one left image without its right partner, which readers skip as an
// unpaired name) — nothing half-written.
#pragma once

#include <cstdint>
#include <string>

#include <opencv2/core.hpp>

#include "raven/core/rig.h"

namespace raven::live {

struct RecorderOptions {
  std::string dir;  // the sequence folder to create (required)
  // PNG compression level 0..9: 1 is about 3x faster than OpenCV's default
  // 3 for ~10% larger files, which keeps 640x480 recording at camera rate.
  int png_compression = 1;
  std::string Check() const;
};

class SequenceRecorder {
 public:
  // Creates DIR, DIR/left, DIR/right and writes DIR/rig.yml. Refuses (throws
  // std::runtime_error naming DIR) a DIR that already holds left/ or right/
  // images: a recording never overwrites another. Throws
  // std::invalid_argument for bad options.
  SequenceRecorder(const RecorderOptions& options, const Rig& rig);

  // Writes the next pair (CV_8UC3, the rig's size). Throws std::runtime_error
  // naming the file when it cannot be written.
  void Write(const cv::Mat& left, const cv::Mat& right);

  int64_t frames_written() const { return frames_; }
  const std::string& dir() const { return options_.dir; }

 private:
  RecorderOptions options_;
  int64_t frames_ = 0;
};

}  // namespace raven::live
