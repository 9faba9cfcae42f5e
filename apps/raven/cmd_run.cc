// raven run: the RavenVision pipeline over a sequence folder, two image
// folders, two video files or two cameras; detections as JSON lines
// (CONTRACT "Detections"), optionally an annotated video. A thin layer over
// raven::RunPipeline.
#include <algorithm>
#include <atomic>
#include <csignal>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "commands.h"
#include "raven/dense/dense_outputs.h"
#include "raven/io/records.h"
#include "raven/io/rig_file.h"
#include "raven/live/live_display.h"
#include "raven/live/recorder.h"
#include "raven/pipeline/raven_pipeline.h"
#include "raven/pipeline/runner.h"
#include "raven/recognition/label_detections.h"
#include "raven/recognition/library_file.h"
#include "raven/source/stereo_source.h"
#include "raven/stopgo/stopgo_pipeline.h"

namespace raven::cli {
namespace {

struct RunFlags {
  std::string sequence, left, right;
  std::vector<std::string> rig;
  std::string pipeline = "raven";
  std::string stopgo_classifier = "full";  // --pipeline stopgo: A.2 classifier
  bool stopgo_tolerance = false;           // --pipeline stopgo: A.2 misclassification tolerance
  std::string out, video;
  std::string library;  // --library: object library labelling each detection (thesis 3.8)
  int64_t max_frames = -1;
  bool timings = false, quiet = false;
  std::string scheme = ContrastSchemeName(RavenPipelineOptions{}.features.scheme);
  double colour_likeness = RavenPipelineOptions{}.features.colour_likeness_threshold;
  std::string fit_windows = RavenPipelineOptions{}.fit_windows ? "on" : "off";
  double fit_tolerance = RavenPipelineOptions{}.window_fit.tolerance;
  int second_fit_px = RavenPipelineOptions{}.window_fit.second_fit_min_px;
  double hybrid_extension = RavenPipelineOptions{}.window_fit.max_hybrid_extension;
  double faint_fit = RavenPipelineOptions{}.window_fit.faint_tolerance_ratio;
  double fit_min_fill = RavenPipelineOptions{}.window_fit.min_fill_ratio;
  int fit_min_fill_box = RavenPipelineOptions{}.window_fit.min_fill_box_px;
  std::string low_contrast_windows = "drop";
  std::string merge = "none";
  std::string subpixel = "interpolated";
  bool fuse = false;
  double min_range_m = 2.0;
  double max_range_m = RavenPipelineOptions{}.depth.max_z_m;
  double road_margin_m = RavenPipelineOptions{}.depth.road_surface_max_height_m;
  double below_ground_px = RavenPipelineOptions{}.depth.below_ground_px;
  double max_height_m = RavenPipelineOptions{}.depth.max_height_m;
  double road_patch = RavenPipelineOptions{}.road_patch.fraction;
  int depth_edge_px = RavenPipelineOptions{}.depth_edge.min_width_px;
  std::string left_right_check = "on";
  std::string subpixel_edges = RavenPipelineOptions{}.subpixel_edges.enabled ? "on" : "off";
  double patch_check = RavenPipelineOptions{}.patch_check.enabled ? RavenPipelineOptions{}.patch_check.max_ratio : 0.0;
  std::string interior_test = RavenPipelineOptions{}.depth_edge.interior_test ? "on" : "off";
  double min_disparity_px = RavenPipelineOptions{}.depth.min_disparity_px;
  double max_error = 40.0;
  double max_uniqueness = 0.85;
  int bin_px = 0;
  double duplicate_iou = 0.7;
  int features_threshold = 8;
  double bin_threshold = -1;
  std::string preprocess = "auto";
  std::string registration_apply = "warp";
  int register_every = 1;
  std::string registration_tracking = "on";
  bool infinity_disparity = false;
  // Live operation (issue 8).
  bool show = false, calibration_mode = false, dense = false;
  std::string show_snapshot, record;
  std::string runtime = "auto";
  double rate_fps = 0;
};

// SIGINT / SIGTERM: finish the frame in hand, close the files, exit 130 / 143.
std::atomic<bool> g_stop_requested{false};
volatile std::sig_atomic_t g_stop_signal = 0;
extern "C" void OnStopSignal(int signal_number) {
  g_stop_signal = signal_number;
  g_stop_requested.store(true);
}

OverlapMerge ParseMerge(const std::string& s) {
  if (s == "union") return OverlapMerge::kUnion;
  if (s == "keep-largest") return OverlapMerge::kKeepLargest;
  return OverlapMerge::kNone;
}

SubpixelFit ParseSubpixel(const std::string& s) {
  if (s == "none") return SubpixelFit::kNone;
  if (s == "parabola") return SubpixelFit::kParabola;
  if (s == "equiangular") return SubpixelFit::kEquiangular;
  return SubpixelFit::kInterpolated;
}

// The camera-fault paragraph of the help, from the defaults it describes.
std::string CameraFaultHelp() {
  const SourceOptions source;
  const RunOptions run;
  char text[900];
  std::snprintf(
      text, sizeof text,
      "Camera faults (cam:N): a camera that stalls or disconnects is reported on stderr within "
      "%.1f s (\"no pair from ...\").\nA failed or late grab is retried (thesis 3.3, up to %d "
      "times per pair); after %d failed grabs in a row the camera is\ntaken as disconnected: "
      "released and opened again (same index, size and frame rate), at once and then after\n"
      "%d ms, doubling up to %d ms between attempts, reported as \"cam:N lost, reopening "
      "(attempt K)\" and \"cam:N back\".\nThe run ends cleanly (outputs closed and valid, "
      "\"source ended early: ...\" on stderr) when no pair arrives for %.0f s.",
      run.stall_report_ms / 1000.0, source.max_grab_retries, source.reopen_after_failed_grabs,
      source.reopen_backoff_ms, source.reopen_backoff_max_ms, run.stall_end_ms / 1000.0);
  return text;
}

}  // namespace

Command AddRunCommand(CLI::App& root) {
  auto flags = std::make_shared<RunFlags>();
  Command c;
  CLI::App* app = root.add_subcommand(
      "run",
      "Find, range and size the objects in front of the rig, frame by frame (thesis Figure 3.1):\n"
      "contrast features of the right image -> histogram zooming into object windows ->\n"
      "feature group correspondence against the left image (colour cross optimisation) ->\n"
      "depth mapping. Input: --sequence DIR (CONTRACT sequence folder, rig.yml inside), or\n"
      "--left SRC --right SRC --rig RIG.yml with SRC an image folder, a video file or cam:N.");
  c.app = app;
  app->footer(
      "Output: one JSON line per processed frame (CONTRACT 'Detections'), flushed as written:\n"
      "  {\"frame\": 0, \"latency_ms\": 0.31, \"objects\": [{\"bbox\": [x, y, w, h], "
      "\"disparity_px\": d,\n   \"position_m\": [x, y, z], \"size_m\": [w, h], \"label\": null, ...}]}\n"
      "Boxes in right-image pixels; positions in the thesis frame (right camera origin, x right,\n"
      "y up, z forward, metres). Skipped pairs (missing partner, corrupt file, size mismatch)\n"
      "are reported on stderr and have no line.\n"
      "Example: raven simulate --scenario raven --out seq && raven run --sequence seq --out det.jsonl");

  auto* sequence = app->add_option("--sequence", flags->sequence,
                                   "Sequence folder DIR: DIR/rig.yml, DIR/left/*.png, DIR/right/*.png")
                       ->check(CLI::ExistingDirectory);
  auto* left = app->add_option("--left", flags->left, "Left source: image folder, video file or cam:N");
  auto* right = app->add_option("--right", flags->right, "Right source: same kind as --left");
  auto* rig = app->add_option("--rig", flags->rig,
                              "Rig file (rig.yml, CONTRACT); required with --left/--right, "
                              "overrides DIR/rig.yml with --sequence. OpenCV stereo_calib's "
                              "output is accepted too: --rig intrinsics.yml --rig extrinsics.yml "
                              "(the image size is then taken from the first frame)")
                  ->expected(1, 2)
                  ->check(CLI::ExistingFile);
  sequence->excludes(left)->excludes(right);
  left->needs(right)->needs(rig);
  right->needs(left);
  app->add_option("--pipeline", flags->pipeline,
                  "Pipeline: raven (default, thesis Figure 3.1) | stopgo (the Stop&Go baseline of "
                  "thesis Appendix A: both images pixel-classified, correspondence row by row and "
                  "class by class, ground-plane and world-limit validation, objects by a "
                  "z-histogram). stopgo uses --min-range-m and --contrast-threshold and the "
                  "--stopgo-* flags; the other pipeline flags are RavenVision's")
      ->check(CLI::IsMember({"raven", "stopgo"}));
  app->add_option("--stopgo-classifier", flags->stopgo_classifier,
                  "--pipeline stopgo: pixel classifier of both images (A.2): full (Stop&Go's "
                  "81-class contrast classifier on the grayscale, default) | colour (the thesis's "
                  "colour classifier)")
      ->check(CLI::IsMember({"full", "colour", "color"}));
  app->add_flag("--stopgo-tolerance", flags->stopgo_tolerance,
                "--pipeline stopgo: pair leftover features with neighbouring classes (A.2's "
                "misclassification tolerance: one neighbour digit one step off; default off)");
  app->add_option("--out", flags->out, "Detections JSON-lines file to write");
  app->add_option("--library", flags->library,
                  "Object library (raven library build --out LIB; the five thesis signs: "
                  "build/signs.ravenlib): each detection's box in the right image is recognised "
                  "(thesis 3.8 multiscale nominal frequency) and its \"label\" / \"label_score\" "
                  "set; null when nothing matches. Default: no labelling (label null)")
      ->check(CLI::ExistingFile);
  app->add_option("--video", flags->video,
                  "Annotated video to write (.mp4, mp4v codec; .avi for MJPG): the right image, "
                  "object windows and ranges");
  app->add_option("--max-frames", flags->max_frames, "Stop after N processed frames (default: all)")
      ->check(CLI::PositiveNumber);
  app->add_flag("--timings", flags->timings,
                "Add per-stage timings (\"timings_ms\") to every detections line");
  app->add_flag("--quiet", flags->quiet, "No progress or summary on stderr");
  // Pipeline choices (each thesis scheme selectable, defaults chosen by measurement).
  app->add_option("--features", flags->scheme,
                  "Contrast feature scheme (Figure 4.2): full | colour | half | blurred-half "
                  "(default colour: with window fitting, on the raven drives, confidence 0.93 "
                  "against 0.86 with the thesis's blurred-half)")
      ->check(CLI::IsMember({"full", "colour", "color", "half", "blurred-half"}));
  app->add_option("--colour-likeness", flags->colour_likeness,
                  "Colour likeness threshold of the colour scheme (A.2), eq. 3-1 distance "
                  "(default 30)")
      ->check(CLI::Range(1.0, 442.0));
  app->add_option("--fit-windows", flags->fit_windows,
                  "Fit each zoom window to the colour region it lies on before correspondence "
                  "(beyond the thesis; default on: on the raven drives confidence 0.94 against "
                  "0.86 without, width error 12 % against 33 %)")
      ->check(CLI::IsMember({"on", "off"}));
  app->add_option("--fit-tolerance", flags->fit_tolerance,
                  "--fit-windows: largest colour distance (eq. 3-1) from the object's colour "
                  "(default 34)")
      ->check(CLI::Range(1.0, 442.0));
  app->add_option("--second-fit-px", flags->second_fit_px,
                  "--fit-windows: a zoom window at least this many pixels on each side is fitted "
                  "a second time, from its most conspicuous colour unlike the first fit's (a sign "
                  "beside a dark shadow that won the first seed), and both fits are ranged "
                  "(default 4; 0: off; on the raven drives confidence 0.948 against 0.934 off, "
                  "at about 1.15x the time)")
      ->check(CLI::Range(0, 100000));
  app->add_option("--hybrid-extension", flags->hybrid_extension,
                  "--fit-windows: when the hybrid region (a sign's figure joining its face) "
                  "reaches past the face's own region on a side by more than this fraction of the "
                  "face's size, the face's box is ranged beside it (a leak into a dark facade "
                  "window behind a sign; default 0.25, < 0: off; hd yield confidence 1.00 "
                  "against 0.90 off)")
      ->check(CLI::Range(-1.0, 16.0));
  app->add_option("--faint-fit", flags->faint_fit,
                  "--fit-windows: a window whose most conspicuous colour stands out from its "
                  "surroundings by less than the fit tolerance / this ratio is also filled with "
                  "this ratio x that contrast (a faint far sign, which the fill at the tolerance "
                  "runs into its background), and that region's box is ranged beside the fit "
                  "when it lies within 3 px of the window (default 0.6; 0: off; on the raven "
                  "drives the targets' confidence 0.969 against 0.955 off, yield 0.95 against 0.88, "
                  "phantoms 0.17 against 0.16 a frame)")
      ->check(CLI::Range(0.0, 0.99));
  app->add_option("--fit-min-fill", flags->fit_min_fill,
                  "--fit-windows: a hybrid colour region (a sign's face with its figure) whose box "
                  "has at least --fit-min-fill-box pixels must fill at least this share of it, its "
                  "holes counted in, or the face's own colour region is kept (a face is compact: "
                  "a triangle or a diamond fills half its box; a region that is not leaked along "
                  "the clutter, a tree crown's shadows into the next crown; default 0.45; 0: off; "
                  "on the raven drives 0.133 phantoms a frame against 0.150 off, hd 0.87 against "
                  "0.95, every target's confidence the same)")
      ->check(CLI::Range(0.0, 1.0));
  app->add_option("--fit-min-fill-box", flags->fit_min_fill_box,
                  "--fit-windows: the smallest box, in pixels, whose hybrid region --fit-min-fill "
                  "tests (default 30: a smaller region's share is too coarse to tell)")
      ->check(CLI::Range(1, 100000000));
  app->add_option("--low-contrast-windows", flags->low_contrast_windows,
                  "--fit-windows: zoom windows on nothing conspicuous (no pixel stands out from "
                  "the colours around the window: road, lawn, sky, facade) are dropped before "
                  "correspondence, or kept (default drop: on the raven drives 0.17 phantoms a "
                  "frame against 0.22 kept, the targets' confidence 0.969 against 0.970)")
      ->check(CLI::IsMember({"drop", "keep"}));
  app->add_option("--merge", flags->merge,
                  "Overlapping zoom windows: union (3.5) | keep-largest (4.5.1) | none (default: on the raven drive confidence 0.05 union, 0.17 keep-largest, 0.32 none)")
      ->check(CLI::IsMember({"union", "keep-largest", "none"}));
  app->add_flag("--fuse", flags->fuse,
                "Fuse corresponded windows at about the same place and range (4.3.3; off by "
                "default, it lowered the confidence of detection on the raven drive)");
  app->add_option("--subpixel", flags->subpixel,
                  "Subpixel disparity: none (thesis) | parabola | equiangular | interpolated "
                  "(default)")
      ->check(CLI::IsMember({"none", "parabola", "equiangular", "interpolated"}));
  app->add_option("--min-range-m", flags->min_range_m,
                  "Nearest range searched, metres: bounds the disparity search (default 2)")
      ->check(CLI::Range(0.1, 1000.0));
  app->add_option("--max-range-m", flags->max_range_m,
                  "World limit (A.4): windows ranged farther than this are dropped, metres (default 250)")
      ->check(CLI::Range(1.0, 100000.0));
  app->add_option("--min-disparity-px", flags->min_disparity_px,
                  "World limit in the disparity: windows matched at or below this many pixels are too far "
                  "to range and are dropped (default 1: at f s / 1 px, 74 m for the raven rig; 0: off)")
      ->check(CLI::Range(0.0, 1000.0));
  app->add_option("--road-margin-m", flags->road_margin_m,
                  "Road-surface rejection (4.3.2): a window whose top edge is less than this above the "
                  "ground is a marking on the road, metres; needs camera_height_m in the rig (default 0.8, 0: off)")
      ->check(CLI::Range(0.0, 100.0));
  app->add_option("--below-ground-px", flags->below_ground_px,
                  "World limit under the road: a window whose bottom edge, raised by this many pixels, is "
                  "still below the ground at its range is dropped; needs camera_height_m in the rig "
                  "(default 1, 0: off)")
      ->check(CLI::Range(0.0, 1000.0));
  app->add_option("--max-height-m", flags->max_height_m,
                  "World limit over the road (A.4): a window whose bottom edge is higher than this above "
                  "the ground is dropped (tree crowns, the sky between them), metres; needs camera_height_m "
                  "in the rig (default 4.5: road vehicles are at most about 4 m tall; 0: off)")
      ->check(CLI::Range(0.0, 1000.0));
  app->add_option("--road-patch", flags->road_patch,
                  "Road-patch test: a window 6 px or taller whose lower half matches at a larger disparity "
                  "than its upper half by more than this fraction of a flat road's step is road surface; "
                  "needs camera_height_m in the rig (default 0.5, 0: off)")
      ->check(CLI::Range(0.0, 100.0));
  app->add_option("--depth-edge-px", flags->depth_edge_px,
                  "Depth-edge test: a window at least this wide whose left and right halves match at "
                  "clearly different disparities lies across a depth edge and is reported as the half "
                  "its match came from (default 6, 0: off)")
      ->check(CLI::Range(0, 100000));
  app->add_option("--interior-test", flags->interior_test,
                  "Interior test: a window at least --depth-edge-px wide whose interior (less a "
                  "quarter of its width each side) matches at a clearly different disparity is "
                  "dropped (its match came from its borders: sky or a far facade seen between two "
                  "trees): on (default) | off")
      ->check(CLI::IsMember({"on", "off"}));
  app->add_option("--subpixel-edges", flags->subpixel_edges,
                  "Sub-pixel edges: a fitted window's size and centre are measured with its four "
                  "edges placed between pixels by the colours of the pixels they cross (a pixel half "
                  "covered by the object is half way between its colour and the background's); the "
                  "box written stays in whole pixels: on (default) | off")
      ->check(CLI::IsMember({"on", "off"}));
  app->add_option("--left-right-check", flags->left_right_check,
                  "Left-right check: a window whose match, matched back from the left image, shows "
                  "something farther than the window was found (a background hidden from the left "
                  "camera beside an object) is dropped: on (default) | off")
      ->check(CLI::IsMember({"on", "off"}));
  app->add_option("--patch-check", flags->patch_check,
                  "Patch check: a window is dropped unless its pixels match the left image at its "
                  "disparity clearly better than at its band's rival (the error curve's next-best "
                  "minimum): its mean colour distance must be at most this ratio of the rival's. A band "
                  "(columns averaged over the rows) can match where the pixels do not: on the raven "
                  "drives the check drops a quarter of the detections that lie on an object more than "
                  "1 px off its disparity, phantoms 0.17 -> 0.15 a frame (default 0.85, 0: off)")
      ->check(CLI::Range(0.0, 100.0));
  app->add_option("--max-error", flags->max_error,
                  "Largest mean colour distance (eq. 3-1) accepted for a window match (default 40)")
      ->check(CLI::Range(0.1, 442.0));
  app->add_option("--max-uniqueness", flags->max_uniqueness,
                  "Largest best/rival error ratio accepted (0 unique .. 1 ambiguous; default 0.85)")
      ->check(CLI::Range(0.01, 1.0));

  app->add_option("--bin-px", flags->bin_px,
                  "Histogram zooming bin size, pixels (default: 6/160 of the image width)")
      ->check(CLI::Range(2, 4096));
  app->add_option("--bin-threshold", flags->bin_threshold,
                  "Histogram zooming: features per pixel of bin side a bin needs (default 0.5)")
      ->check(CLI::Range(0.01, 100.0));
  app->add_option("--duplicate-iou", flags->duplicate_iou,
                  "Drop zoom windows overlapping a stronger one by this intersection over union "
                  "(0 keeps all; default 0.7)")
      ->check(CLI::Range(0.0, 1.0));
  app->add_option("--contrast-threshold", flags->features_threshold,
                  "Contrast threshold T of the gray-level schemes, 8-bit levels (default 8)")
      ->check(CLI::Range(0, 254));
  app->add_option("--preprocess", flags->preprocess,
                  "Registration preprocessing (thesis 3.4): estimate the left camera's vertical "
                  "shift and roll every frame (smoothed over frames, held through frames it "
                  "cannot trust) and remove them. on | off | auto (default: on unless the rig "
                  "has an OpenCV calibration, whose rectification already aligns the rows; a "
                  "correction under 0.1 px is not applied)")
      ->check(CLI::IsMember({"on", "off", "auto"}));
  app->add_option("--registration-apply", flags->registration_apply,
                  "How the correction is applied: warp (the left image warped once per frame, "
                  "default) | on-read (the thesis's way, 4.2: coordinates transformed when "
                  "correspondence reads the left image, no copy)")
      ->check(CLI::IsMember({"warp", "on-read"}));
  app->add_option("--register-every", flags->register_every,
                  "Estimate the registration on one frame in N and hold it in between (default 1; "
                  "a tracked estimate costs about 0.05 ms at 160x120, the misalignment drifts "
                  "slowly)")
      ->check(CLI::Range(1, 100000));
  app->add_option("--registration-tracking", flags->registration_tracking,
                  "on (default): once a frame gives a good estimate, each later estimate refines "
                  "the current correction from matched points alone (no colour bands, each point "
                  "searched on its predicted row; about half the cost), falling back to the full "
                  "estimate when that is not trusted (a knocked rig, a textureless view) | off: "
                  "the full estimate every time")
      ->check(CLI::IsMember({"on", "off"}));
  app->add_flag("--infinity-disparity", flags->infinity_disparity,
                "With --preprocess: also estimate the disparity of the far background (a rotation "
                "of a camera about the vertical axis adds about f tan(yaw) to every disparity, "
                "the error the thesis's preprocessor could not see, 4.2) and remove it (off by "
                "default: the far background of a scene is not at infinity)");
  // Live operation.
  app->add_flag("--show", flags->show,
                "Open a live window (needs a display; on a headless machine use xvfb-run): the right "
                "image with the object windows, range, size and label; a top-down map with range "
                "rings every 10 m to 60 m; frame rate, latency, per-stage timings and dropped "
                "frames. " + live::LiveDisplay::KeyHelp() + ". Without --show no window is opened");
  app->add_flag("--calibration-mode", flags->calibration_mode,
                "With --show (implied): both images side by side with red cross-hairs over each "
                "centre (thesis 4.5) and the live registration estimate (vertical shift px, roll "
                "deg) and the row-alignment error px it implies, for aligning the cameras");
  app->add_flag("--dense", flags->dense,
                "With --show: a live dense depth view beside the HUD (census + semi-global "
                "matching, raven/dense; left-reference, near red, far blue, colours fixed to the "
                "disparity range 0 .. f s / --min-range-m). Computed from the pair the pipeline "
                "matched, as the boxes are: rectified with an OpenCV calibration in the rig, and "
                "with the registration correction when --preprocess warps the left image "
                "(--registration-apply warp; on-read corrects coordinates only)");
  app->add_option("--show-snapshot", flags->show_snapshot,
                  "With --show: write the last image the window showed to this PNG when the run "
                  "ends (for scripts and tests)")
      ->type_name("FILE.png");
  app->add_option("--record", flags->record,
                  "Record the raw pairs as a sequence folder (CONTRACT: DIR/rig.yml, "
                  "DIR/left/000000.png, DIR/right/000000.png, numbered in recording order) for "
                  "later replay (--sequence DIR, raven view) and calibration; DIR must not hold a "
                  "recording yet. Each image is written whole (temp file + rename)")
      ->type_name("DIR");
  app->add_option("--runtime", flags->runtime,
                  "single (read, process, write in turn on one thread) | pipelined (capture, "
                  "processing and output/display on three threads with bounded queues; cameras: "
                  "the newest frame wins, drops counted) | auto (default: pipelined for cameras, "
                  "--show and --record, single otherwise). Detections are identical either way for "
                  "files")
      ->check(CLI::IsMember({"auto", "single", "pipelined"}));
  app->add_option("--rate", flags->rate_fps,
                  "Read at most this many pairs per second, frames per second (replay a recording "
                  "in real time; default 0: as fast as possible)")
      ->check(CLI::Range(0.0, 10000.0));
  app->footer(std::string(app->get_footer()) +
              "\nStopping: SIGINT (Ctrl-C) or SIGTERM finish the frame being processed, write its "
              "line, close the\ndetections file and finalise the video and recording, then exit "
              "130 (SIGINT) or 143 (SIGTERM); q in the --show window ends the run the same way with exit 0.\nEvery detections line is flushed as written, so "
              "a killed run (SIGKILL) loses only the frames not yet written:\nthe frame in flight (--runtime "
              "single), or also the few waiting in the queues (pipelined, at most 4).\n" +
              CameraFaultHelp());

  c.run = [=]() -> int {
    const RunFlags& f = *flags;
    if (f.sequence.empty() && f.left.empty())
      throw CLI::RequiredError("an input (--sequence DIR, or --left SRC --right SRC --rig RIG.yml)");
    SourceOptions source_options;
    auto open_source = [&] {
      return f.sequence.empty() ? OpenStereoSource(f.left, f.right, source_options)
                                : OpenSequenceFolder(f.sequence, source_options);
    };
    Rig rig_model;
    if (f.rig.size() == 2) {
      // stereo_calib's files carry no image size: take it from the first
      // pair the source delivers, then start the stream again.
      std::unique_ptr<StereoSource> probe = open_source();
      StereoFrame first;
      ReadResult r;
      do {
        r = probe->Read(first);
      } while (r.status == ReadStatus::kSkipped);
      if (r.status != ReadStatus::kOk)
        throw std::runtime_error(probe->Describe() + ": no readable pair to take the image size from");
      rig_model = ReadOpenCvStereoCalib(f.rig[0], f.rig[1], first.left.cols, first.left.rows);
    } else {
      rig_model = ReadRigFile(f.rig.empty() ? f.sequence + "/rig.yml" : f.rig[0]);
    }
    source_options.expected_size = cv::Size(rig_model.image_width, rig_model.image_height);
    std::unique_ptr<StereoSource> source = open_source();

    RavenPipelineOptions options;
    options.features.scheme = *ParseContrastScheme(f.scheme);
    options.min_range_m = f.min_range_m;
    options.depth.max_z_m = std::max(f.max_range_m, options.depth.min_z_m + 0.1);
    options.depth.min_disparity_px = f.min_disparity_px;
    options.depth.reject_road_surface = f.road_margin_m > 0;
    if (f.road_margin_m > 0) options.depth.road_surface_max_height_m = f.road_margin_m;
    options.depth.below_ground_px = f.below_ground_px;
    options.depth.max_height_m = f.max_height_m;
    options.road_patch.fraction = f.road_patch;
    options.depth_edge.min_width_px = f.depth_edge_px;
    options.left_right.enabled = f.left_right_check == "on";
    options.subpixel_edges.enabled = f.subpixel_edges == "on";
    options.patch_check.enabled = f.patch_check > 0;
    if (f.patch_check > 0) options.patch_check.max_ratio = f.patch_check;
    options.depth_edge.interior_test = f.interior_test == "on";
    options.fuse_by_range = f.fuse;
    options.correspondence.subpixel = ParseSubpixel(f.subpixel);
    options.correspondence.max_error = f.max_error;
    options.correspondence.max_uniqueness_ratio = f.max_uniqueness;
    options.features.contrast_threshold = f.features_threshold;
    options.features.colour_likeness_threshold = f.colour_likeness;
    options.fit_windows = f.fit_windows == "on";
    options.window_fit.tolerance = f.fit_tolerance;
    options.window_fit.second_fit_min_px = f.second_fit_px;
    options.window_fit.max_hybrid_extension = f.hybrid_extension;
    options.window_fit.faint_tolerance_ratio = f.faint_fit;
    options.window_fit.min_fill_ratio = f.fit_min_fill;
    options.window_fit.min_fill_box_px = f.fit_min_fill_box;
    options.correspond_low_contrast_windows = f.low_contrast_windows == "keep";
    if (f.bin_px > 0) options.zoom_bin_fraction = static_cast<double>(f.bin_px) / rig_model.image_width;
    if (f.bin_threshold > 0) options.zoom.bin_threshold_per_px = f.bin_threshold;
    options.zoom.merge = ParseMerge(f.merge);
    options.duplicate_iou = f.duplicate_iou;
    options.preprocess = f.preprocess == "on"    ? PreprocessMode::kOn
                         : f.preprocess == "off" ? PreprocessMode::kOff
                                                 : PreprocessMode::kAuto;
    options.registration_apply =
        f.registration_apply == "on-read" ? RegistrationApply::kOnRead : RegistrationApply::kWarp;
    options.registration.estimate_every = f.register_every;
    options.registration.track = f.registration_tracking == "on";
    options.registration.estimate.estimate_infinity_disparity = f.infinity_disparity;
    std::unique_ptr<FramePipeline> pipeline;
    if (f.pipeline == "stopgo") {
      stopgo::StopGoPipelineOptions stopgo_options;
      stopgo_options.features.scheme = *ParseContrastScheme(f.stopgo_classifier);
      stopgo_options.features.contrast_threshold = f.features_threshold;
      stopgo_options.correspondence.class_tolerance = f.stopgo_tolerance;
      stopgo_options.min_range_m = f.min_range_m;
      pipeline = std::make_unique<stopgo::StopGoPipeline>(rig_model, stopgo_options);
    } else {
      pipeline = std::make_unique<RavenPipeline>(rig_model, options);
    }
    // --library: label the detections after the pipeline (a decorator, so the
    // runner and the writers are unchanged; labelling counts in the latency).
    std::unique_ptr<FramePipeline> labelling;
    if (!f.library.empty())
      labelling = std::make_unique<recognition::LabellingPipeline>(
          *pipeline, recognition::ObjectRecognizer(recognition::ReadLibraryFile(f.library)));
    FramePipeline& configured = labelling ? *labelling : *pipeline;

    RunOptions run;
    run.detections_path = f.out;
    run.video_path = f.video;
    run.max_frames = f.max_frames;
    run.stage_timings = f.timings;
    const bool show_progress = !f.quiet;
    RunProgress progress;
    if (show_progress) {
      progress = [](int64_t done, std::optional<int64_t> total) {
        if (total && *total > 0) {
          const int64_t step = std::max<int64_t>(1, *total / 10);
          if (done % step == 0 || done == *total)
            std::cerr << "frame " << done << "/" << *total << "\n";
        } else if (done % 100 == 0) {
          std::cerr << "frame " << done << "\n";
        }
      };
    }
    RunWarning warning = [&](const std::string& line) {
      if (!f.quiet) std::cerr << "raven run: warning: " << line << "\n";
    };
    std::cerr.flush();
    // Live operation: the display and the recorder observe every processed
    // frame (on the output thread when pipelined).
    const bool show = f.show || f.calibration_mode;
    run.max_rate_fps = f.rate_fps;
    run.pipelined = f.runtime == "pipelined" ||
                    (f.runtime == "auto" && (source->IsLive() || show || !f.record.empty()));
    std::unique_ptr<live::LiveDisplay> display;
    std::unique_ptr<live::SequenceRecorder> recorder;
    std::vector<TruthFrame> truth;
    if (show) {
      live::LiveDisplayOptions display_options;
      display_options.calibration_mode = f.calibration_mode;
      display_options.final_snapshot_path = f.show_snapshot;
      display_options.stop = &g_stop_requested;
      display_options.hud.map.hfov_deg = rig_model.hfov_deg;
      // A live readout needs a few updates a second, not one per frame.
      display_options.calibration_estimate_every = source->IsLive() ? 5 : 1;
      display = std::make_unique<live::LiveDisplay>(display_options);
      const std::string truth_path = f.sequence.empty() ? "" : f.sequence + "/truth.jsonl";
      if (!truth_path.empty() && std::filesystem::exists(truth_path)) truth = ReadTruthFile(truth_path);
    }
    if (!f.record.empty()) {
      live::RecorderOptions recorder_options;
      recorder_options.dir = f.record;
      recorder = std::make_unique<live::SequenceRecorder>(recorder_options, rig_model);
    }
    std::unique_ptr<dense::DenseDepthView> depth;
    if (display && f.dense) {
      dense::DenseOptions dense_options;
      // The disparity of the nearest range searched: d = f s / z (eq. 3-15).
      const double focal_px = dense::DenseFocalLengthPx(rig_model, rig_model.image_width);
      dense_options.max_disparity = std::clamp(
          static_cast<int>(std::ceil(focal_px * rig_model.baseline_m / f.min_range_m)), 1, 2000);
      depth = std::make_unique<dense::DenseDepthView>(dense_options,
                                                      dense::ColouriseForRange(dense_options));
    }
    run.observe_matched_left = depth != nullptr;
    RunObserver observer;
    if (display || recorder) {
      const std::string described = source->Describe();
      observer = [&, described](const RunFrameView& v) {
        if (recorder) recorder->Write(v.frame.left, v.frame.right);
        if (!display) return true;
        live::DisplayInput in;
        in.left = &v.frame.left;
        in.right = &v.frame.right;
        in.matched_right = &v.matched_right;
        in.objects = &v.result.detections;
        const int64_t index = v.frame.index;
        if (index >= 0 && index < static_cast<int64_t>(truth.size()) && truth[index].frame == index)
          in.truth = &truth[index].objects;
        in.status.frame = index;
        in.status.latency_ms = v.latency_ms;
        in.status.end_to_end_ms = v.capture_to_output_ms;
        in.status.timings = v.result.timings;
        in.status.frames_dropped = v.frames_dropped;
        in.status.recording = recorder != nullptr;
        in.status.source = described;
        if (depth) {
          // The pair the boxes come from (rectified, registration-corrected),
          // so that the dense rows line up as the sparse matcher's do.
          const bool matched = !v.matched_left.empty() && !v.matched_right.empty();
          in.side_view = &depth->Update(matched ? v.matched_left : v.frame.left,
                                        matched ? v.matched_right : v.frame.right);
          in.side_view_title = "dense depth (left ref.)";
        }
        return display->Show(in);
      };
    }
    g_stop_requested.store(false);
    run.stop = &g_stop_requested;
    struct sigaction action {};
    action.sa_handler = OnStopSignal;
    sigemptyset(&action.sa_mask);
    struct sigaction old_int {}, old_term {};
    sigaction(SIGINT, &action, &old_int);
    sigaction(SIGTERM, &action, &old_term);
    RunSummary s;
    try {
      s = RunPipeline(*source, configured, run, progress, warning, observer);
    } catch (...) {
      sigaction(SIGINT, &old_int, nullptr);
      sigaction(SIGTERM, &old_term, nullptr);
      throw;
    }
    sigaction(SIGINT, &old_int, nullptr);
    sigaction(SIGTERM, &old_term, nullptr);
    if (display) display->Close();
    if (s.frames_dropped > 0 && !f.quiet)
      std::cerr << "raven run: " << s.frames_dropped
                << " frames dropped (newest frame wins while processing is busy)\n";
    if (recorder && !f.quiet)
      std::cerr << "raven run: recorded " << recorder->frames_written() << " pairs to " << f.record << "\n";
    if (!s.end_reason.empty()) std::cerr << "raven run: source ended early: " << s.end_reason << "\n";
    if (!f.quiet) {
      std::fprintf(stderr,
                   "raven run: %lld frames processed, %lld skipped, %lld detections; latency "
                   "median %.3f ms, p95 %.3f ms (registration %.3f, features %.3f, zoom %.3f, "
                   "correspondence %.3f, depth %.3f ms mean)\n",
                   static_cast<long long>(s.frames_processed), static_cast<long long>(s.frames_skipped),
                   static_cast<long long>(s.detections), s.latency_ms_median, s.latency_ms_p95,
                   s.stage_ms_mean.registration_ms, s.stage_ms_mean.features_ms, s.stage_ms_mean.zoom_ms,
                   s.stage_ms_mean.correspondence_ms, s.stage_ms_mean.depth_ms);
    }
    if (s.interrupted) {
      if (!f.quiet) std::cerr << "raven run: interrupted; outputs closed after frame " << s.frames_processed << "\n";
      return g_stop_signal == SIGTERM ? 143 : 130;
    }
    return s.frames_processed > 0 || s.stopped_by_observer ? 0 : 1;
  };
  return c;
}

}  // namespace raven::cli
