// What to simulate: the rig, its true optics and camera effects, and which
// scene; the named scenarios of `raven simulate --scenario` (ideal, raven,
// hd, crosshair); and the scene builders.
//
// The rig follows CONTRACT: origin at the right camera's optical centre, x
// right, y up, z forward; the left camera at x = -baseline_m. The NOMINAL
// parameters are what the manufacturer states and what rig.yml records; the
// TRUE ones (lens, misalignment, gains) are what is rendered and what
// scenario.json records, so that later stages can be scored on recovering
// them (registration 3.4/4.2, cross-hair calibration 4.5, chessboard).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "raven/sim/optics.h"
#include "raven/sim/scene.h"

namespace raven::sim {

enum class SceneKind {
  kDrive,      // the rig drives up a two-lane road towards a parked SUV and five signs
  kCrosshair,  // the thesis's cross-hair calibration set-up (4.5, Figure 4.11)
};

// Effects applied to one camera's rendered image, in this order: optical
// blur, colour gain and offset, sensor noise, 8-bit quantisation.
struct CameraEffects {
  // Per-channel gain in R, G, B order (people's order; the images are BGR).
  // 1 = the right camera's response. Thesis 4.4.1: "unmatched color
  // characteristics between CCD sensors" broke correspondence.
  std::array<double, 3> gain_rgb{1.0, 1.0, 1.0};
  // Per-channel offset in R, G, B order, 8-bit levels, added after the gain.
  std::array<double, 3> offset_rgb{0.0, 0.0, 0.0};
  // Gaussian sensor noise, standard deviation in 8-bit levels per channel.
  double noise_sigma = 0.0;
  // Gaussian optical blur, standard deviation in pixels; 0 = sharp optics.
  double blur_sigma_px = 0.0;

  std::string Check() const;
};

struct SimulationOptions {
  std::string scenario = "ideal";    // scenario name, recorded in scenario.json
  SceneKind scene = SceneKind::kDrive;  // which scene to build
  int width = 160;                   // image width, pixels (thesis cameras: 160x120 capture)
  int height = 120;                  // image height, pixels
  int frames = 60;                   // frames rendered (crosshair: exactly 60 = 3 x 4 x 5)
  uint64_t seed = 1;                 // seeds placement jitter, textures and noise
  int aa = 3;                        // anti-aliasing: aa x aa stratified samples per pixel; 1 = none
  int tile_px = 8;                   // culling tile size, pixels (speed only; output is identical;
                                     // >= the image size = no culling, the reference path)
  double baseline_m = 0.5;           // camera separation s, metres (eq. 3-14)
  double camera_height_m = 1.5;      // optical centres above the ground, metres
  double nominal_hfov_deg = 57.0;    // manufacturer's horizontal view angle -> rig.yml (1.7)
  double nominal_vfov_deg = 41.0;    // manufacturer's vertical view angle -> rig.yml (1.7)
  LensOptions left_lens;             // TRUE optics of the left camera (default: perfect 57x41)
  LensOptions right_lens;            // TRUE optics of the right camera
  Misalignment left_misalignment;    // left sensor roll and vertical shift (default: aligned)
  CameraEffects left_effects;        // left camera's gain mismatch, noise, blur (default: none)
  CameraEffects right_effects;       // right camera's noise and blur (default: none)
  double start_distance_m = 60.0;    // drive: rig to the SUV's rear face in the first frame, metres
  double end_distance_m = 3.0;       // drive: ... in the last frame, metres

  // Empty when valid, else a message naming the bad field.
  std::string Check() const;
};

// The named scenarios, in the order --help lists them.
std::vector<std::string> ScenarioNames();
// One line describing a scenario, for --help.
std::string ScenarioDescription(const std::string& name);
// The options of a named scenario. Throws std::invalid_argument on an
// unknown name. Fields can then be overridden (the CLI's flags do that).
SimulationOptions ScenarioOptions(const std::string& name);

// ---- Scene building ----------------------------------------------------

// World z of the SUV's rear face in the drive scene (the rig starts
// start_distance_m before it).
inline constexpr double kDriveSuvRearZ = 100.0;
// World x of the centre of the rig's (right-hand) lane.
inline constexpr double kDriveLaneCentreX = 1.75;

// Builds the scene for the options (deterministic for options.seed).
// Throws std::invalid_argument when options.Check() fails.
Scene BuildScene(const SimulationOptions& options);

// World position of the rig frame's origin (the right camera's optical
// centre) in a frame. Drive: in the middle of the right lane, moving
// uniformly from start_distance_m to end_distance_m before the SUV.
// Crosshair: fixed.
Vec3 RigPositionWorld(const SimulationOptions& options, int frame);

// The cross-hair target of a crosshair frame, in the rig frame: its centre
// (metres) and the grid indices (horizontal 0..2, depth 0..3, height 0..4).
// frame = (horizontal * 4 + depth) * 5 + height.
struct CrosshairTarget {
  cv::Point3d centre_in_rig_m;
  int horizontal = 0, depth = 0, height = 0;
};
CrosshairTarget CrosshairTargetForFrame(const SimulationOptions& options, int frame);

// Depths of the four cross-hair rows, metres (after thesis 4.5, which
// calibrated out to 3.327 m).
inline constexpr std::array<double, 4> kCrosshairDepthsM{1.5, 2.0, 2.5, 3.0};
// The cross's extent (both arms), metres, and the card behind it.
inline constexpr double kCrosshairExtentM = 0.2;
inline constexpr double kCrosshairCardM = 0.3;

}  // namespace raven::sim
