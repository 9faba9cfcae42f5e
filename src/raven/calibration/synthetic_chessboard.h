// Chessboard stereo pairs rendered through a simulated rig's TRUE cameras
// (raven::sim: lens distortion, the left sensor's misalignment, blur and
// noise), so that the simulated rig can be calibrated by chessboard the way
// a real one is (`raven calibrate render-chessboard`, then `raven calibrate
// chessboard`). The simulator itself renders drives and the cross-hair lab,
// not boards; this ray-casts one textured plane per pose with the same
// camera model (sim::SimCamera::RayAt), anti-aliased.
//
// Library target raven_calibration_sim (raven_calibration + raven_sim), so
// that raven_calibration itself does not depend on the simulator.
#pragma once

#include <cstdint>
#include <string>

#include <opencv2/core.hpp>

#include "raven/sim/scenario.h"

namespace raven::calibration {

struct SyntheticChessboardOptions {
  cv::Size board{9, 6};          // inner corners (OpenCV's sample board: 9x6)
  // Square side, metres: a 1.2 x 0.84 m board. A 0.5 m baseline shares
  // only part of the two views near the rig, so the board must stand ~2 m
  // away to be seen whole by both; there 0.12 m squares are 7-10 px wide on
  // the 160 px raven cameras.
  double square_m = 0.12;
  int pairs = 40;                // poses rendered: the boards stay mid-view, so many are needed
  double min_distance_m = 1.8;   // board centre to the rig, metres
  double max_distance_m = 2.6;
  double max_tilt_deg = 35.0;    // largest turn of the board about x or y, degrees
  int aa = 4;                    // samples per pixel side (anti-aliasing)
  uint64_t seed = 1;             // poses and noise
  std::string Check() const;
};

struct SyntheticChessboardResult {
  int pairs = 0;           // pairs written (left01.png + right01.png, ...)
  int poses_tried = 0;     // random poses drawn until `pairs` fitted both images
};

// Renders the pairs into out_dir (created; existing leftNN/rightNN files are
// replaced, each written atomically) with the optics of `scenario` (its
// width, height, baseline, left/right lenses, left misalignment, camera
// blur and noise). Throws std::invalid_argument for bad options or a bad
// scenario, std::runtime_error when out_dir cannot be written.
SyntheticChessboardResult RenderChessboardPairs(const sim::SimulationOptions& scenario,
                                                const SyntheticChessboardOptions& options,
                                                const std::string& out_dir);

}  // namespace raven::calibration
