// The evaluator of `raven eval`: scores one pipeline's detections against
// ground truth the way the thesis does (Formwalt 2000): confidence in
// detection per target (4.4, Figures 4.7-4.9), phantoms per frame, and the
// relative position and size errors of detected targets (4.5, Figures
// 4.21-4.30), all against normalized distance (range over the geometric mean
// of the target's dimensions, the thesis's unit) and range in metres.
// Tolerances and their justification: options.h.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "raven/eval/matching.h"
#include "raven/eval/options.h"
#include "raven/io/records.h"

namespace raven::eval {

// Statistics of one relative error over a set of samples (fractions, not
// per cent). All but count are meaningless when count is 0.
struct ErrorStats {
  size_t count = 0;       // samples with a defined error
  double bias = 0;        // mean signed error
  double mean_abs = 0;    // mean |error|
  double rms = 0;         // sqrt(mean error^2)
  double median_abs = 0;  // median |error| (mean of the middle two for an even count)
};

// Computes ErrorStats of the values (any order).
ErrorStats ComputeErrorStats(std::vector<double> values);

// One target in one frame in which it is present in the truth.
struct TargetFrame {
  int64_t frame = 0;
  double range_m = 0;                         // D = |position_true|, metres
  std::optional<double> normalized_distance;  // D / sqrt(w_true * h_true); empty for a 0 size
  int detections_on = 0;                      // windows on the target (> 1: blocking)
  bool selected = false;                      // some window on it (4.4 "properly selected")
  bool detected = false;                      // some window on it correctly corresponded
  double confidence = 0;                      // WindowConfidence at this frame, [0, 1]
  // Errors of the detection that measures it: the correctly corresponded
  // window on it with the largest overlap with the truth box. All empty when
  // not detected.
  RelativeErrors errors;
};

// Detection statistics of a target, or pooled over the (target, frame)
// samples of a label or of all targets.
struct DetectionSummary {
  size_t frames_present = 0;   // (target, frame) pairs present in the truth
  size_t frames_selected = 0;  // ... of which selected
  size_t frames_detected = 0;  // ... of which detected
  double confidence = 0;       // mean of the per-frame confidences, 0 when none present
  std::array<ErrorStats, kNumErrorKinds> errors;  // over the detected frames
};

struct TargetResult {
  std::string id;                   // truth id
  std::string label;                // truth label
  std::vector<TargetFrame> frames;  // the frames it is present in, in frame order
  DetectionSummary summary;
};

struct LabelResult {
  std::string label;
  size_t targets = 0;  // distinct target ids with this label
  DetectionSummary summary;
};

struct PhantomStats {
  size_t total = 0;                // detections on no truth object, all frames
  size_t max_per_frame = 0;
  double mean_per_frame = 0;       // total / truth frames
  std::vector<std::pair<int64_t, int>> per_frame;  // (truth frame, phantoms) for every truth frame
};

struct EvalReport {
  EvalOptions options;                 // the options it was made with
  size_t truth_frames = 0;             // frames in the truth
  size_t detection_frames = 0;         // frames in the detections
  size_t missing_detection_frames = 0; // truth frames with no detections line (nothing detected)
  size_t detections = 0;               // detection windows, all frames
  size_t detections_on_targets = 0;    // ... on a target
  size_t detections_on_clutter = 0;    // ... on a non-target truth object (not phantoms)
  PhantomStats phantoms;
  std::optional<double> mean_latency_ms;  // over the detection frames; empty when none
  std::optional<double> max_latency_ms;
  std::vector<TargetResult> targets;  // in order of first appearance in the truth
  std::vector<LabelResult> labels;    // sorted by label
  DetectionSummary overall;           // pooled over all targets
};

// Checks what Evaluate needs of the truth on its own: strictly increasing
// frames, no id twice in one frame, an id keeps its label. Throws
// std::invalid_argument naming the frame ("frame 3: object id 'stop-1'
// appears twice"). Evaluate calls it; callers that want to tell truth
// errors from detection errors call it first.
void ValidateTruth(const std::vector<TruthFrame>& truth);

// Scores detections against truth. Both are in strictly increasing frame
// order (as ReadTruthFile / ReadDetectionsFile return them). A truth frame
// with no detections line counts as processed with nothing found. Throws
// std::invalid_argument when options.Check() fails, when ValidateTruth
// fails, when the detections frames are out of order or one is not a truth
// frame ("frame 17: in the detections but not in the truth").
EvalReport Evaluate(const std::vector<TruthFrame>& truth,
                    const std::vector<DetectionFrame>& detections, const EvalOptions& options);

// One pipeline's report with the name it is shown under (table columns,
// plot keys) and where its detections came from.
struct PipelineReport {
  std::string name;    // e.g. "raven", "stopgo", or the detections file's stem
  std::string source;  // the detections file, as given
  EvalReport report;
};

}  // namespace raven::eval
