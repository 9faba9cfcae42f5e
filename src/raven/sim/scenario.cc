#include "raven/sim/scenario.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace raven::sim {
namespace {

std::string Describe(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

std::string Prefixed(const std::string& prefix, const std::string& error) {
  return error.empty() ? error : prefix + "." + error;
}

}  // namespace

std::string CameraEffects::Check() const {
  const char* names[3] = {"R", "G", "B"};
  for (int c = 0; c < 3; ++c) {
    if (!(gain_rgb[c] > 0.0 && gain_rgb[c] <= 4.0))
      return std::string("gain_rgb[") + names[c] + "] must be in (0, 4], got " +
             Describe(gain_rgb[c]);
    if (!(std::abs(offset_rgb[c]) <= 255.0))
      return std::string("offset_rgb[") + names[c] + "] must be in [-255, 255] levels, got " +
             Describe(offset_rgb[c]);
  }
  if (!(noise_sigma >= 0.0 && noise_sigma <= 100.0))
    return "noise_sigma must be in [0, 100] levels, got " + Describe(noise_sigma);
  if (!(blur_sigma_px >= 0.0 && blur_sigma_px <= 50.0))
    return "blur_sigma_px must be in [0, 50] pixels, got " + Describe(blur_sigma_px);
  return {};
}

std::string SimulationOptions::Check() const {
  if (width < 16 || width > 8192) return "width must be in [16, 8192] pixels, got " + std::to_string(width);
  if (height < 16 || height > 8192)
    return "height must be in [16, 8192] pixels, got " + std::to_string(height);
  if (frames < 1 || frames > 100000) return "frames must be in [1, 100000], got " + std::to_string(frames);
  if (scene == SceneKind::kCrosshair && frames != 60)
    return "frames must be 60 for the crosshair scene (3 horizontal x 4 depths x 5 heights), got " +
           std::to_string(frames);
  if (aa < 1 || aa > 8) return "aa must be in [1, 8] samples per pixel side, got " + std::to_string(aa);
  if (tile_px < 2 || tile_px > 8192)
    return "tile_px must be in [2, 8192], got " + std::to_string(tile_px);
  if (!(baseline_m > 0.0 && baseline_m <= 10.0))
    return "baseline_m must be in (0, 10] metres, got " + Describe(baseline_m);
  if (!(camera_height_m >= 0.2 && camera_height_m <= 2.8))
    return "camera_height_m must be in [0.2, 2.8] metres, got " + Describe(camera_height_m);
  if (!(nominal_hfov_deg > 1.0 && nominal_hfov_deg < 170.0))
    return "nominal_hfov_deg must be in (1, 170) degrees, got " + Describe(nominal_hfov_deg);
  if (!(nominal_vfov_deg > 1.0 && nominal_vfov_deg < 170.0))
    return "nominal_vfov_deg must be in (1, 170) degrees, got " + Describe(nominal_vfov_deg);
  for (const auto& [name, lens] : {std::pair{"left_lens", &left_lens}, std::pair{"right_lens", &right_lens}}) {
    if (std::string e = lens->Check(); !e.empty()) return std::string(name) + "." + e;
    if (lens->hfov_deg >= 150.0 || lens->vfov_deg >= 150.0)
      return std::string(name) + ": view angles must be below 150 degrees";
    try {
      (void)IntrinsicsFromLens(width, height, *lens);
    } catch (const std::invalid_argument& e) {
      return std::string(name) + ": " + e.what();
    }
  }
  if (std::string e = Prefixed("left_misalignment", left_misalignment.Check()); !e.empty()) return e;
  if (std::string e = Prefixed("left_effects", left_effects.Check()); !e.empty()) return e;
  if (std::string e = Prefixed("right_effects", right_effects.Check()); !e.empty()) return e;
  if (scene == SceneKind::kDrive) {
    if (!(end_distance_m >= 0.5))
      return "end_distance_m must be >= 0.5 metres, got " + Describe(end_distance_m);
    if (!(start_distance_m >= end_distance_m && start_distance_m <= 95.0))
      return "start_distance_m must be in [end_distance_m, 95] metres, got " +
             Describe(start_distance_m);
  }
  return {};
}

std::vector<std::string> ScenarioNames() { return {"ideal", "raven", "hd", "crosshair"}; }

std::string ScenarioDescription(const std::string& name) {
  if (name == "ideal")
    return "perfect identical pinhole cameras (true = nominal 57x41 deg), aligned, no noise, "
           "blur or gain mismatch; 160x120, aa 3";
  if (name == "raven")
    return "the thesis's rig: 160x120, nominal 57x41 deg but true 55x40 deg with barrel "
           "distortion k1 -0.17 k2 0.025, left misaligned (shift 1.5 px, roll 0.4 deg), "
           "left gain R,G,B 1.06,0.97,1.03, noise 3 levels, blur 0.6/0.5 px, aa 3";
  if (name == "hd")
    return "1280x720, nominal and true 60x36 deg, good optics (k1 -0.02), aligned, noise 1 "
           "level, blur 0.4 px, aa 2";
  if (name == "crosshair")
    return "the cross-hair calibration set-up of thesis 4.5: a black cross on a white card at "
           "3 horizontal x 4 depths (1.5-3 m) x 5 heights = 60 frames, raven optics";
  throw std::invalid_argument("unknown scenario '" + name + "'");
}

SimulationOptions ScenarioOptions(const std::string& name) {
  SimulationOptions o;
  o.scenario = name;
  if (name == "ideal") {
    // Defaults are the ideal rig: true optics == nominal, nothing else.
    return o;
  }
  if (name == "raven" || name == "crosshair") {
    // The thesis's measured reality (4.5): the 57 x 41 rating is wrong
    // (effective alpha_max 55.0 deg, eq. 4-1) and the lenses show a fisheye
    // effect (Figure 4.10). The registration the thesis needed (3.4) comes
    // from a slightly rolled, shifted left camera; its colour mismatch
    // (4.4.1) from different CCD responses.
    LensOptions lens;
    lens.hfov_deg = 55.0;
    lens.vfov_deg = 40.0;
    lens.k1 = -0.17;
    lens.k2 = 0.025;
    o.left_lens = lens;
    o.right_lens = lens;
    o.left_misalignment.shift_px = 1.5;
    o.left_misalignment.roll_deg = 0.4;
    o.left_effects.gain_rgb = {1.06, 0.97, 1.03};
    o.left_effects.offset_rgb = {2.0, -1.0, 0.0};
    o.left_effects.noise_sigma = 3.0;
    o.left_effects.blur_sigma_px = 0.6;
    o.right_effects.noise_sigma = 3.0;
    o.right_effects.blur_sigma_px = 0.5;
    if (name == "crosshair") {
      o.scene = SceneKind::kCrosshair;
      o.frames = 60;
    }
    return o;
  }
  if (name == "hd") {
    // A modern HD camera pair: square pixels at 60 deg horizontally give
    // 2 atan(360 / 1108.5) = 36.0 deg vertically.
    o.width = 1280;
    o.height = 720;
    o.aa = 2;
    o.nominal_hfov_deg = 60.0;
    o.nominal_vfov_deg = 36.0;
    LensOptions lens;
    lens.hfov_deg = 60.0;
    lens.vfov_deg = 36.0;
    lens.k1 = -0.02;
    o.left_lens = lens;
    o.right_lens = lens;
    o.left_effects.noise_sigma = 1.0;
    o.left_effects.blur_sigma_px = 0.4;
    o.right_effects.noise_sigma = 1.0;
    o.right_effects.blur_sigma_px = 0.4;
    return o;
  }
  throw std::invalid_argument("unknown scenario '" + name +
                              "' (known: ideal, raven, hd, crosshair)");
}

Vec3 RigPositionWorld(const SimulationOptions& options, int frame) {
  if (options.scene == SceneKind::kCrosshair) return {0.0, options.camera_height_m, 0.0};
  const double travel = options.start_distance_m - options.end_distance_m;
  const double f = options.frames > 1 ? static_cast<double>(frame) / (options.frames - 1) : 0.0;
  // The rig's midpoint drives down the middle of the right lane; the
  // right camera (the rig origin) sits half a baseline to its right.
  return {kDriveLaneCentreX + 0.5 * options.baseline_m, options.camera_height_m,
          kDriveSuvRearZ - options.start_distance_m + f * travel};
}

CrosshairTarget CrosshairTargetForFrame(const SimulationOptions& options, int frame) {
  if (frame < 0 || frame >= 60)
    throw std::invalid_argument("crosshair frame must be in [0, 60), got " + std::to_string(frame));
  CrosshairTarget t;
  t.horizontal = frame / 20;
  t.depth = (frame / 5) % 4;
  t.height = frame % 5;
  const double z = kCrosshairDepthsM[t.depth];
  const double tan_h = std::tan(0.5 * options.right_lens.hfov_deg * M_PI / 180.0);
  const double tan_v = std::tan(0.5 * options.right_lens.vfov_deg * M_PI / 180.0);
  // Spread over most of the field both cameras share: horizontally about
  // the rig's midline (x = -s/2), vertically about the optical axes.
  const double half_overlap = z * tan_h - 0.5 * options.baseline_m;
  const double x = -0.5 * options.baseline_m + (t.horizontal - 1) * 0.6 * half_overlap;
  const double y = (t.height - 2) * 0.5 * 0.65 * z * tan_v;
  t.centre_in_rig_m = {x, y, z};
  return t;
}

}  // namespace raven::sim
