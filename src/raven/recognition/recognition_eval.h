// The evaluation of thesis 4.6, redone on the simulator's signs: the
// five-sign library; test images of each of the five and of four signs NOT
// in the library at the sizes they have at 10, 25 and 50 m through the
// raven scenario's optics, with +-10 deg rotation, +-30 % illumination,
// sensor noise and blur (sign_views.h); threshold characteristic curves
// (false alarms and missed detections against threshold, Figures
// 4.32-4.36); and the NCC template-matching baseline (ncc_baseline.h) on the
// same images in the same run.
//
// Counting, per method, sign and distance: a library sign is a HIT when it
// gets its own label and a MISS otherwise (no label, or another label -- the
// latter is also a FALSE ALARM of that other label); a distractor is
// REJECTED when it gets no label and a false alarm otherwise.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "raven/recognition/ncc_baseline.h"
#include "raven/recognition/object_library.h"
#include "raven/recognition/sign_views.h"

namespace raven::recognition {

struct RecognitionEvalOptions {
  std::vector<double> distances_m{10.0, 25.0, 50.0};  // thesis 4.6 (Figure 4.31)
  int images_per_sign = 20;      // test images per sign and distance
  uint64_t seed = 4600;          // of the test images (never the library views' seed)
  double max_rotation_deg = 10.0;  // the goals' +-10 deg
  double min_illumination = 0.7;   // the goals' +-30 %
  double max_illumination = 1.3;
  double noise_sigma = 3.0;        // raven scenario
  double min_blur_sigma_px = 0.3;  // around the raven right camera's 0.5 px
  double max_blur_sigma_px = 0.7;
  double box_jitter_px = 0.0;      // detector box error, whole pixels per edge
  // The library's views (when no library is passed) and the baseline's
  // templates. Default: the default library's (signs.ravenlib).
  SignViewSetOptions views;
  LibraryBuildOptions build;       // when the library is built here
  bool baseline = true;            // also run NCC template matching
  // Also run a library of the thesis's own signature, F of the grayscale
  // alone (kGray, no chromaticity), built from the same views: what the
  // extensions bring. Ignored when a library is given.
  bool thesis_ablation = true;
  SignCamera camera;

  std::string Check() const;
};

// One sign at one distance under one method.
struct EvalCell {
  std::string sign;
  double distance_m = 0;
  bool in_library = false;
  int images = 0;
  int correct = 0;      // library sign: own label; distractor: no label
  int unlabelled = 0;   // no label
  int wrong_label = 0;  // another label (false alarm of that label)
};

struct MethodReport {
  std::string name;         // "nf-per-scale", "nf-single", "nf-gray-F-only-per-scale", "ncc"
  std::string description;  // one line for tables
  std::vector<EvalCell> cells;  // signs in library-then-distractor order, by distance
  double us_per_object = 0;     // mean wall time per object, signature + match, one core

  // Summaries over the cells.
  int Misses(double distance_m) const;             // library signs at that distance
  int FalseAlarms(double distance_m) const;        // wrong labels at that distance (all signs)
  int MaxMissesPerSign(double distance_m) const;   // worst library sign at that distance
  int DistractorImages() const;
  int DistractorsRejected() const;
};

// Threshold characteristic curve of one label (Figures 4.32-4.36).
struct CurvePoint {
  double threshold = 0;
  int false_alarms = 0;  // test images of other signs (library and distractors) accepted
  int misses = 0;        // test images of this sign not accepted
};
struct ThresholdCurve {
  std::string label;
  std::string method;     // "nf-single", "nf-per-scale" (x: factor on the trained
                          // thresholds, 1 = as trained), "ncc" (x: 1 - ncc)
  double chosen = 0;      // the threshold leave-one-out training chose
  CurvePoint at_chosen;   // this label's false alarms and misses there
  std::vector<CurvePoint> points;
  // The test-set optimum (what the thesis picked, on its test images).
  double best_threshold = 0;
  int best_mistakes = 0;
};

struct RecognitionEvalReport {
  RecognitionEvalOptions options;
  std::vector<std::string> library_labels;
  std::vector<std::string> distractor_labels;
  int library_views = 0;
  std::vector<MethodReport> methods;
  std::vector<ThresholdCurve> curves;

  const MethodReport* Find(const std::string& name) const;
};

// Renders the test set, builds the library from options.views unless
// `library` is given (it must hold the five sign labels), and runs every
// method. Deterministic except for the timings. Throws std::invalid_argument
// when options.Check() fails or the library lacks a sign label.
RecognitionEvalReport EvaluateSignRecognition(const RecognitionEvalOptions& options,
                                              const ObjectLibrary* library = nullptr);

// The test images of the evaluation (exposed for `raven library eval
// --save-images` and tests): per sign (library then distractors) and
// distance, images_per_sign views.
std::vector<SignView> RenderTestSet(const RecognitionEvalOptions& options);

// The README table (Markdown): per method and distance, misses and false
// alarms of the library signs, worst sign at each distance, distractors
// rejected, time per object.
std::string MarkdownTable(const RecognitionEvalReport& report);
// Per sign detail (Markdown).
std::string MarkdownDetail(const RecognitionEvalReport& report);
// Per sign and method, from the threshold characteristics: mistakes (false
// alarms + misses of that label alone) at the trained threshold, and at the
// best threshold for the test images themselves -- the thesis's protocol
// (4.6 chose its thresholds on its test photographs), an optimistic bound.
std::string MarkdownThresholds(const RecognitionEvalReport& report);

struct RecognitionPlotOptions {
  std::string gnuplot = "gnuplot";  // executable name on PATH, or a path
  double timeout_s = 120;           // gnuplot is killed after this long
};

// Writes out_dir/metrics.json, table.md and, when gnuplot is found,
// thresholds_<label>.png per library label (three panels: nf-single,
// nf-per-scale, ncc). Returns the PNG files written (empty without
// gnuplot). Throws std::runtime_error naming the file on a write failure or
// when gnuplot fails.
std::vector<std::string> WriteRecognitionReport(const RecognitionEvalReport& report,
                                                const std::filesystem::path& out_dir,
                                                const RecognitionPlotOptions& plots = {});

}  // namespace raven::recognition
