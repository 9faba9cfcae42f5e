// Images of the simulator's road signs (src/raven/sim/sign_drawing.h) as the
// `raven` scenario's right camera sees them at a given distance: the
// library's views and the evaluation's test images (thesis 4.6: signs
// photographed at about 10, 25 and 50 m).
//
// One view is a small patch: a procedural background (sky, foliage, wall or
// soil, random colour and texture), the sign drawn at its physical size
// (SignDimensions) through the camera's focal lengths (160x120 px over the
// true 55 x 40 deg view angles of the raven scenario: fx = 153.7 px, fy =
// 164.8 px, so pixels are not square), rotated in its plane, scaled in
// brightness (illumination), then the camera's optical blur and sensor noise
// (raven scenario: Gaussian, 3 levels) and 8-bit quantisation. The sign is
// rendered with supersampling (at least ~96 samples across it) and area
// averaging, so a 2.5-pixel sign at 50 m is the blend a camera would record.
// Lens distortion is not modelled (signs are small; near the centre the
// raven lens's k1 = -0.17 changes their size by under 2 %).
//
// The box is the sign's true bounding box in the patch (its shape's extent
// with at least half coverage, rounded to whole pixels) -- the "precise
// target boundaries" 4.6.1 names as a prerequisite; box_jitter_px widens or
// narrows each edge at random to model a detector's error.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <opencv2/core.hpp>

#include "raven/recognition/object_library.h"

namespace raven::recognition {

// The camera the signs are seen through.
struct SignCamera {
  int width_px = 160;      // raven scenario: 160x120 (thesis 4.1)
  int height_px = 120;
  double hfov_deg = 55.0;  // TRUE view angles of the raven scenario's lens (thesis 4.5)
  double vfov_deg = 40.0;
  double fx_px() const;    // (width / 2) / tan(hfov / 2)
  double fy_px() const;
  std::string Check() const;
};

// The cameras of the simulator's scenarios (sim/scenario.h) by name:
// "raven" (the defaults above: the thesis's 160x120 camera, where a 0.75 m
// sign is 2.3 px across at 50 m) and "hd" (1280x720 over 60x36 deg: 16.6 px
// at 50 m, closer to what a photograph like the thesis's Figure 4.31
// resolves). nullopt for another name.
std::optional<SignCamera> SignCameraByName(std::string_view name);

struct SignViewParams {
  std::string label = "stop";  // a sim sign label (library or distractor)
  double distance_m = 10.0;    // along the optical axis, metres
  double rotation_deg = 0.0;   // in-plane rotation, degrees, positive anticlockwise
  double illumination = 1.0;   // gain on the sign's colour (1 = as drawn)
  double noise_sigma = 3.0;    // Gaussian sensor noise, 8-bit levels (raven scenario: 3)
  double blur_sigma_px = 0.5;  // Gaussian optical blur, pixels (raven right camera: 0.5)
  double offset_x_px = 0.0;    // sub-pixel position of the sign's centre, [0, 1) px
  double offset_y_px = 0.0;
  double box_jitter_px = 0.0;  // each box edge moved by a random whole number in
                               // [-jitter, jitter] px (0 = the true box)
  uint64_t seed = 1;           // background, noise and jitter

  std::string Check() const;
};

struct SignView {
  cv::Mat image;   // CV_8UC3 BGR patch: the sign with background around it
  cv::Mat alpha;   // CV_8UC1, the sign's coverage 0..255 (before blur and noise)
  cv::Rect box;    // the sign's box in image (see the top of this file)
  SignViewParams params;
};

// Throws std::invalid_argument when params.Check() or camera.Check() fails
// (unknown label included).
SignView RenderSignView(const SignViewParams& params, const SignCamera& camera = {});

// Random views per label, with every parameter drawn independently.
struct SignViewSetOptions {
  std::vector<std::string> labels;  // empty = the five library signs (sim::LibrarySignLabels)
  int views_per_label = 256;        // per label: sizes 2-20 px densely covered (README: 64 -> 256 halves the misses)
  double min_distance_m = 8.0;      // distances drawn log-uniformly in [min, max]: equal
  double max_distance_m = 60.0;     //   numbers of views per octave of apparent size
  double max_rotation_deg = 10.0;   // rotation uniform in [-max, max] (the evaluation's +-10)
  double min_illumination = 0.7;    // illumination uniform in [min, max] (+-30 %)
  double max_illumination = 1.3;
  double noise_sigma = 3.0;         // as the raven scenario
  double min_blur_sigma_px = 0.3;   // blur uniform in [min, max] around the raven 0.5 px
  double max_blur_sigma_px = 0.7;
  double box_jitter_px = 0.0;
  uint64_t seed = 7;                // the default library's seed; the evaluation uses others

  std::string Check() const;
};

// views_per_label views of each label, label by label. Deterministic for
// the options (and the same on every platform: see sim/noise.h).
std::vector<SignView> RenderSignViewSet(const SignViewSetOptions& options,
                                        const SignCamera& camera = {});

// The view as a library image: its box cropped from the patch as BGRA, the
// alpha channel the sign's coverage (the colour is the camera's, background
// included; alpha only weights the sub-images, see object_library.h).
cv::Mat LibraryImage(const SignView& view);

// File name of a view inside its label folder, e.g. "d012.3m_r-04.1_i1.12_s7.png".
std::string ViewFileName(const SignView& view, int index);

// The views as BuildLibrary's input.
std::vector<LabelledImage> AsLabelledImages(const std::vector<SignView>& views);

}  // namespace raven::recognition
