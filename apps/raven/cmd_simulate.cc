// raven simulate --scenario NAME --out DIR [flags]: renders a synthetic
// stereo sequence folder (CONTRACT "Stereo sequence folder") with exact
// ground truth. A thin layer over raven::sim::Simulate.
#include <unistd.h>

#include <array>
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>

#include "commands.h"
#include "raven/sim/scenario.h"
#include "raven/sim/simulate.h"

namespace raven::cli {
namespace {

std::optional<std::array<double, 3>> ParseTriple(const std::string& text) {
  std::array<double, 3> v{};
  std::stringstream in(text);
  std::string part;
  int n = 0;
  while (std::getline(in, part, ',')) {
    if (n >= 3) return std::nullopt;
    try {
      size_t used = 0;
      v[n] = std::stod(part, &used);
      if (used != part.size()) return std::nullopt;
    } catch (const std::exception&) {
      return std::nullopt;
    }
    ++n;
  }
  if (n != 3) return std::nullopt;
  return v;
}

CLI::Validator TripleValidator(double lo, double hi, bool open_lo) {
  return CLI::Validator(
      [lo, hi, open_lo](std::string& s) -> std::string {
        const auto v = ParseTriple(s);
        if (!v) return "expected three comma-separated numbers R,G,B, got '" + s + "'";
        for (double x : *v)
          if ((open_lo ? !(x > lo) : !(x >= lo)) || !(x <= hi))
            return "each value must be in " + std::string(open_lo ? "(" : "[") +
                   std::to_string(lo) + ", " + std::to_string(hi) + "], got '" + s + "'";
        return {};
      },
      "R,G,B");
}

struct SimulateFlags {
  std::string scenario = "raven";
  std::string out;
  int width = 0, height = 0, frames = 0, aa = 0;
  uint64_t seed = 1;
  double k1 = 0, k2 = 0, k3 = 0, p1 = 0, p2 = 0;
  double hfov = 0, vfov = 0, nominal_hfov = 0, nominal_vfov = 0;
  double baseline = 0, camera_height = 0, roll = 0, shift = 0, yaw = 0;
  std::string gain, gain_offset;
  double noise = 0, blur = 0, start_m = 0, end_m = 0;
  std::string preview;
  bool force = false, quiet = false;
};

std::string ScenarioHelp() {
  std::string s = "Scenarios (--scenario):\n";
  for (const std::string& name : sim::ScenarioNames())
    s += "  " + name + std::string(name.size() < 10 ? 10 - name.size() : 1, ' ') +
         sim::ScenarioDescription(name) + "\n";
  s += "\nOutput: DIR/rig.yml (the NOMINAL rig), DIR/left/NNNNNN.png, DIR/right/NNNNNN.png,\n"
       "DIR/truth.jsonl (per frame: every object visible in the right image with its box,\n"
       "position_m, size_m and true disparity_px), DIR/scenario.json (the TRUE optics,\n"
       "misalignment, gains, noise, blur, seed and per-frame rig position). The folder is\n"
       "written whole or not at all. Flags given explicitly override the scenario's values.\n"
       "Frame: origin at the right camera, x right, y up, z forward, metres.";
  return s;
}

}  // namespace

Command AddSimulateCommand(CLI::App& root) {
  auto flags = std::make_shared<SimulateFlags>();
  Command c;
  CLI::App* app = root.add_subcommand(
      "simulate",
      "Render a synthetic stereo drive (or the cross-hair lab) with exact ground truth.\n"
      "The rig drives up a two-lane road from ~60 m to ~3 m behind a parked SUV, past the\n"
      "five library signs (crosswalk, do-not-enter, merge-left, stop, yield) on posts, trees,\n"
      "buildings and telephone poles. Deterministic for a --seed.");
  c.app = app;
  app->footer(ScenarioHelp());

  const auto names = sim::ScenarioNames();
  app->add_option("--scenario", flags->scenario, "Named scenario (see below); default raven")
      ->check(CLI::IsMember(names));
  app->add_option("--out", flags->out, "Output sequence folder DIR (refused if not empty, see --force)")
      ->required();
  auto* width = app->add_option("--width", flags->width,
                                "Image width, pixels (scenario default: 160; hd 1280)")
                    ->check(CLI::Range(16, 8192));
  auto* height = app->add_option("--height", flags->height,
                                 "Image height, pixels (scenario default: 120; hd 720)")
                     ->check(CLI::Range(16, 8192));
  app->add_option("--seed", flags->seed,
                  "Random seed: placement jitter, textures, sensor noise (default 1)");
  auto* frames = app->add_option("--frames", flags->frames,
                                 "Frames to render; the drive keeps its start and end distances "
                                 "(default 60; crosshair: exactly 60)")
                     ->check(CLI::Range(1, 100000));
  auto* aa = app->add_option("--aa", flags->aa,
                             "Anti-aliasing: N x N samples per pixel, 1 = none (default 3; hd 2)")
                 ->check(CLI::Range(1, 8));
  auto* k1 = app->add_option("--k1", flags->k1,
                             "TRUE radial distortion k1 of both lenses, OpenCV model on normalised "
                             "coordinates; < 0 = barrel (ideal 0, raven -0.17, hd -0.02)")
                 ->check(CLI::Range(-10.0, 10.0));
  auto* k2 = app->add_option("--k2", flags->k2, "TRUE radial distortion k2 (ideal 0, raven 0.025)")
                 ->check(CLI::Range(-10.0, 10.0));
  auto* k3 = app->add_option("--k3", flags->k3, "TRUE radial distortion k3 (default 0)")
                 ->check(CLI::Range(-10.0, 10.0));
  auto* p1 = app->add_option("--p1", flags->p1, "TRUE tangential distortion p1 (default 0)")
                 ->check(CLI::Range(-1.0, 1.0));
  auto* p2 = app->add_option("--p2", flags->p2, "TRUE tangential distortion p2 (default 0)")
                 ->check(CLI::Range(-1.0, 1.0));
  auto* hfov = app->add_option("--hfov-deg", flags->hfov,
                               "TRUE full horizontal view angle of both cameras, degrees, "
                               "distortion included (ideal 57, raven 55, hd 60)")
                   ->check(CLI::Range(2.0, 149.0));
  auto* vfov = app->add_option("--vfov-deg", flags->vfov,
                               "TRUE full vertical view angle, degrees (ideal 41, raven 40, hd 36)")
                   ->check(CLI::Range(2.0, 149.0));
  auto* nominal_hfov = app->add_option("--nominal-hfov-deg", flags->nominal_hfov,
                                       "NOMINAL horizontal view angle written to rig.yml, degrees "
                                       "(default 57; hd 60)")
                           ->check(CLI::Range(2.0, 169.0));
  auto* nominal_vfov = app->add_option("--nominal-vfov-deg", flags->nominal_vfov,
                                       "NOMINAL vertical view angle written to rig.yml, degrees "
                                       "(default 41; hd 36)")
                           ->check(CLI::Range(2.0, 169.0));
  auto* baseline = app->add_option("--baseline-m", flags->baseline,
                                   "Camera separation, metres (default 0.5)")
                       ->check(CLI::Range(0.01, 10.0));
  auto* camera_height = app->add_option("--camera-height-m", flags->camera_height,
                                        "Optical centres above the ground, metres (default 1.5)")
                            ->check(CLI::Range(0.2, 2.8));
  auto* roll = app->add_option("--roll-deg", flags->roll,
                               "Left sensor roll about the image centre, degrees; + = the matching "
                               "left row grows with the column (ideal 0, raven 0.4)")
                   ->check(CLI::Range(-45.0, 45.0));
  auto* yaw = app->add_option("--yaw-deg", flags->yaw,
                              "Left camera turned about the vertical axis, degrees; + = towards "
                              "the right, disparities shrink by about f tan(yaw) (default 0)")
                  ->check(CLI::Range(-10.0, 10.0));
  auto* shift = app->add_option("--shift-px", flags->shift,
                                "Left image vertical shift, pixels; + = content lower in the left "
                                "image (ideal 0, raven 1.5). Convention of 'raven register'.")
                    ->check(CLI::Range(-1000.0, 1000.0));
  auto* gain = app->add_option("--gain", flags->gain,
                               "Left camera colour gains R,G,B relative to the right "
                               "(ideal 1,1,1; raven 1.06,0.97,1.03)")
                   ->check(TripleValidator(0.0, 4.0, true));
  auto* gain_offset = app->add_option("--gain-offset", flags->gain_offset,
                                      "Left camera colour offsets R,G,B, 8-bit levels "
                                      "(ideal 0,0,0; raven 2,-1,0)")
                          ->check(TripleValidator(-255.0, 255.0, false));
  auto* noise = app->add_option("--noise", flags->noise,
                                "Gaussian sensor noise sigma of both cameras, 8-bit levels "
                                "(ideal 0, raven 3, hd 1)")
                    ->check(CLI::Range(0.0, 100.0));
  auto* blur = app->add_option("--blur", flags->blur,
                               "Gaussian optical blur sigma of both cameras, pixels "
                               "(ideal 0, raven 0.6 left / 0.5 right, hd 0.4)")
                   ->check(CLI::Range(0.0, 50.0));
  auto* start_m = app->add_option("--start-m", flags->start_m,
                                  "Drive: distance from the rig to the SUV's rear in the first "
                                  "frame, metres (default 60)")
                      ->check(CLI::Range(0.5, 95.0));
  auto* end_m = app->add_option("--end-m", flags->end_m,
                                "Drive: ... in the last frame, metres (default 3)")
                    ->check(CLI::Range(0.5, 95.0));
  app->add_option("--preview", flags->preview,
                  "Also write a preview video FILE.mp4 (mp4v; MJPG .avi if mp4 cannot be "
                  "opened): left | right side by side, truth boxes on the right");
  app->add_flag("--force", flags->force, "Replace DIR if it exists and is not empty");
  app->add_flag("--quiet", flags->quiet, "No progress on stderr");

  c.run = [=]() -> int {
    const SimulateFlags& f = *flags;
    sim::SimulationOptions o = sim::ScenarioOptions(f.scenario);
    if (width->count()) o.width = f.width;
    if (height->count()) o.height = f.height;
    o.seed = f.seed;
    if (frames->count()) o.frames = f.frames;
    if (aa->count()) o.aa = f.aa;
    for (sim::LensOptions* lens : {&o.left_lens, &o.right_lens}) {
      if (k1->count()) lens->k1 = f.k1;
      if (k2->count()) lens->k2 = f.k2;
      if (k3->count()) lens->k3 = f.k3;
      if (p1->count()) lens->p1 = f.p1;
      if (p2->count()) lens->p2 = f.p2;
      if (hfov->count()) lens->hfov_deg = f.hfov;
      if (vfov->count()) lens->vfov_deg = f.vfov;
    }
    if (nominal_hfov->count()) o.nominal_hfov_deg = f.nominal_hfov;
    if (nominal_vfov->count()) o.nominal_vfov_deg = f.nominal_vfov;
    if (baseline->count()) o.baseline_m = f.baseline;
    if (camera_height->count()) o.camera_height_m = f.camera_height;
    if (roll->count()) o.left_misalignment.roll_deg = f.roll;
    if (shift->count()) o.left_misalignment.shift_px = f.shift;
    if (yaw->count()) o.left_misalignment.yaw_deg = f.yaw;
    if (gain->count()) o.left_effects.gain_rgb = *ParseTriple(f.gain);
    if (gain_offset->count()) o.left_effects.offset_rgb = *ParseTriple(f.gain_offset);
    for (sim::CameraEffects* e : {&o.left_effects, &o.right_effects}) {
      if (noise->count()) e->noise_sigma = f.noise;
      if (blur->count()) e->blur_sigma_px = f.blur;
    }
    if (start_m->count()) o.start_distance_m = f.start_m;
    if (end_m->count()) o.end_distance_m = f.end_m;
    // Flag combinations the validators cannot see (crosshair needs 60
    // frames, start >= end, a lens that folds over) are usage errors too.
    if (const std::string e = o.Check(); !e.empty()) {
      std::cerr << "raven simulate: " << e << " (see 'raven simulate --help')\n";
      return 2;
    }

    const bool tty = ::isatty(STDERR_FILENO) == 1;
    sim::ProgressCallback progress;
    if (!f.quiet) {
      progress = [tty](int done, int total) {
        if (tty) {
          std::fprintf(stderr, "\rframe %d/%d", done, total);
          if (done == total) std::fputc('\n', stderr);
        } else if (done == total || done % std::max(1, total / 10) == 0) {
          std::fprintf(stderr, "frame %d/%d\n", done, total);
        }
        std::fflush(stderr);
      };
    }
    sim::SimulateOutputOptions output;
    output.force = f.force;
    output.preview_path = f.preview;
    const sim::SimulationResult r = sim::Simulate(o, f.out, output, progress);
    if (!r.preview_note.empty()) std::cerr << "raven simulate: note: " << r.preview_note << "\n";
    std::printf(
        "simulated %d frames (%s, %dx%d, seed %llu) -> %s: %lld truth boxes (%lld of targets), "
        "%d objects, render %.2f s, total %.2f s%s%s\n",
        r.frames, o.scenario.c_str(), o.width, o.height, static_cast<unsigned long long>(o.seed),
        r.out_dir.c_str(), static_cast<long long>(r.object_boxes),
        static_cast<long long>(r.target_boxes), r.distinct_objects, r.render_seconds,
        r.total_seconds, r.preview_path.empty() ? "" : ", preview ", r.preview_path.c_str());
    return 0;
  };
  return c;
}

}  // namespace raven::cli
