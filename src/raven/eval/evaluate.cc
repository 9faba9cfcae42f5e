#include "raven/eval/evaluate.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>
#include <unordered_map>
#include <unordered_set>

#include "raven/eval/confidence.h"

namespace raven::eval {
namespace {

double Norm(const std::array<double, 3>& p) { return std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]); }

template <typename Frames>
void CheckIncreasing(const Frames& frames, const char* what) {
  for (size_t i = 1; i < frames.size(); ++i)
    if (frames[i].frame <= frames[i - 1].frame)
      throw std::invalid_argument(std::string(what) + " frame " + std::to_string(frames[i].frame) +
                                  " does not follow frame " + std::to_string(frames[i - 1].frame));
}

// Accumulates a DetectionSummary over (target, frame) samples.
class SummaryBuilder {
 public:
  void Add(const TargetFrame& f) {
    ++summary_.frames_present;
    summary_.frames_selected += f.selected ? 1 : 0;
    summary_.frames_detected += f.detected ? 1 : 0;
    confidence_sum_ += f.confidence;
    for (int k = 0; k < kNumErrorKinds; ++k)
      if (f.errors[k]) values_[k].push_back(*f.errors[k]);
  }
  DetectionSummary Build() {
    DetectionSummary s = summary_;
    s.confidence = s.frames_present ? confidence_sum_ / static_cast<double>(s.frames_present) : 0.0;
    for (int k = 0; k < kNumErrorKinds; ++k) s.errors[k] = ComputeErrorStats(values_[k]);
    return s;
  }

 private:
  DetectionSummary summary_;
  double confidence_sum_ = 0;
  std::array<std::vector<double>, kNumErrorKinds> values_;
};

// The window that measures a detected target (4.5): among the correctly
// corresponded windows on it, the one covering most of the truth box. With
// blocking this is the largest block; ties go to the window lying more
// fully on the target, then to the smaller disparity error, then to the
// first listed, so the choice never depends on anything but the data.
const Detection* MeasuringDetection(const std::vector<const Detection*>& corresponded,
                                    const TruthObject& truth, const EvalOptions& options) {
  const Detection* best = nullptr;
  double best_overlap = 0, best_share = 0, best_disparity_error = 0;
  for (const Detection* d : corresponded) {
    const double overlap = OverlapArea(d->bbox, truth.bbox);
    const double share = ContainedFraction(d->bbox, truth.bbox, options.box_margin_px);
    const double disparity_error =
        std::abs(JudgedDisparityPx(*d, truth, options).value_or(0.0) - truth.disparity_px);
    bool better = best == nullptr;
    if (!better) {
      if (overlap != best_overlap) better = overlap > best_overlap;
      else if (share != best_share) better = share > best_share;
      else better = disparity_error < best_disparity_error;
    }
    if (better) {
      best = d;
      best_overlap = overlap;
      best_share = share;
      best_disparity_error = disparity_error;
    }
  }
  return best;
}

}  // namespace

void ValidateTruth(const std::vector<TruthFrame>& truth) {
  CheckIncreasing(truth, "truth:");
  std::unordered_map<std::string, std::string> label_of_id;
  std::unordered_set<std::string> ids_in_frame;
  for (const TruthFrame& frame : truth) {
    const std::string at = "frame " + std::to_string(frame.frame) + ": ";
    ids_in_frame.clear();
    for (const TruthObject& o : frame.objects) {
      if (!ids_in_frame.insert(o.id).second)
        throw std::invalid_argument(at + "object id '" + o.id + "' appears twice");
      // A target's confidence is a series over frames; an id that changes
      // label would silently merge two objects into one series.
      auto [it, inserted] = label_of_id.emplace(o.id, o.label);
      if (!inserted && it->second != o.label)
        throw std::invalid_argument(at + "object '" + o.id + "' has label '" + o.label +
                                    "', earlier '" + it->second + "'");
    }
  }
}

ErrorStats ComputeErrorStats(std::vector<double> values) {
  ErrorStats s;
  s.count = values.size();
  if (values.empty()) return s;
  double sum = 0, sum_abs = 0, sum_sq = 0;
  for (double& v : values) {
    sum += v;
    sum_abs += std::abs(v);
    sum_sq += v * v;
    v = std::abs(v);
  }
  const double n = static_cast<double>(values.size());
  s.bias = sum / n;
  s.mean_abs = sum_abs / n;
  s.rms = std::sqrt(sum_sq / n);
  const size_t mid = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(mid), values.end());
  const double upper = values[mid];
  if (values.size() % 2 == 1) {
    s.median_abs = upper;
  } else {
    const double lower = *std::max_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(mid));
    s.median_abs = (lower + upper) / 2;
  }
  return s;
}

EvalReport Evaluate(const std::vector<TruthFrame>& truth,
                    const std::vector<DetectionFrame>& detections, const EvalOptions& options) {
  if (const std::string error = options.Check(); !error.empty())
    throw std::invalid_argument("eval options: " + error);
  ValidateTruth(truth);
  CheckIncreasing(detections, "detections:");

  EvalReport report;
  report.options = options;
  report.truth_frames = truth.size();
  report.detection_frames = detections.size();

  // Every detections frame must be a truth frame: a frame the truth does not
  // know cannot be scored, and silently dropping it would hide a mismatch
  // between the sequence and the run (wrong file, frame offset).
  {
    size_t t = 0;
    for (const DetectionFrame& d : detections) {
      while (t < truth.size() && truth[t].frame < d.frame) ++t;
      if (t == truth.size() || truth[t].frame != d.frame)
        throw std::invalid_argument("frame " + std::to_string(d.frame) +
                                    ": in the detections but not in the truth");
    }
  }
  if (!detections.empty()) {
    double sum = 0, max = detections.front().latency_ms;
    for (const DetectionFrame& d : detections) {
      sum += d.latency_ms;
      max = std::max(max, d.latency_ms);
    }
    report.mean_latency_ms = sum / static_cast<double>(detections.size());
    report.max_latency_ms = max;
  }

  std::unordered_map<std::string, size_t> target_index;
  static const std::vector<Detection> kNoDetections;
  size_t next_detection_frame = 0;

  for (const TruthFrame& frame : truth) {
    const std::vector<Detection>* found = &kNoDetections;
    if (next_detection_frame < detections.size() &&
        detections[next_detection_frame].frame == frame.frame) {
      found = &detections[next_detection_frame].objects;
      ++next_detection_frame;
    } else {
      ++report.missing_detection_frames;
    }
    const std::vector<Detection>& dets = *found;

    const std::vector<int> owner = AssignDetections(dets, frame.objects, options);
    std::vector<std::vector<const Detection*>> on(frame.objects.size());
    int phantoms = 0;
    for (size_t d = 0; d < dets.size(); ++d) {
      if (owner[d] < 0) {
        ++phantoms;
        continue;
      }
      const size_t o = static_cast<size_t>(owner[d]);
      on[o].push_back(&dets[d]);
      if (options.IsTarget(frame.objects[o].label)) ++report.detections_on_targets;
      else ++report.detections_on_clutter;
    }
    report.detections += dets.size();
    report.phantoms.total += static_cast<size_t>(phantoms);
    report.phantoms.max_per_frame = std::max(report.phantoms.max_per_frame, static_cast<size_t>(phantoms));
    report.phantoms.per_frame.emplace_back(frame.frame, phantoms);

    for (size_t o = 0; o < frame.objects.size(); ++o) {
      const TruthObject& object = frame.objects[o];
      if (!options.IsTarget(object.label)) continue;
      auto [it, inserted] = target_index.emplace(object.id, report.targets.size());
      if (inserted) report.targets.push_back(TargetResult{object.id, object.label, {}, {}});
      TargetResult& target = report.targets[it->second];

      TargetFrame tf;
      tf.frame = frame.frame;
      tf.range_m = Norm(object.position_m);
      // The thesis's unit of distance (4.4): range over the geometric mean
      // of the target's true dimensions, so that targets of different sizes
      // are compared at the same apparent size.
      const double geometric_mean = std::sqrt(object.size_m[0] * object.size_m[1]);
      if (geometric_mean > 0 && std::isfinite(tf.range_m / geometric_mean))
        tf.normalized_distance = tf.range_m / geometric_mean;
      tf.detections_on = static_cast<int>(on[o].size());
      tf.selected = !on[o].empty();
      std::vector<const Detection*> corresponded;
      for (const Detection* d : on[o])
        if (IsCorrectlyCorresponded(*d, object, options)) corresponded.push_back(d);
      tf.detected = !corresponded.empty();
      if (const Detection* m = MeasuringDetection(corresponded, object, options))
        tf.errors = ComputeRelativeErrors(*m, object);
      target.frames.push_back(tf);
    }
  }
  if (!report.phantoms.per_frame.empty())
    report.phantoms.mean_per_frame =
        static_cast<double>(report.phantoms.total) / static_cast<double>(report.phantoms.per_frame.size());

  std::map<std::string, std::pair<size_t, SummaryBuilder>> by_label;
  SummaryBuilder overall;
  for (TargetResult& target : report.targets) {
    std::vector<int64_t> frames;
    std::vector<bool> detected;
    frames.reserve(target.frames.size());
    detected.reserve(target.frames.size());
    for (const TargetFrame& f : target.frames) {
      frames.push_back(f.frame);
      detected.push_back(f.detected);
    }
    const std::vector<double> confidence = WindowConfidence(frames, detected, options.window_half_width);
    SummaryBuilder own;
    auto& [label_targets, label_builder] = by_label[target.label];
    ++label_targets;
    for (size_t i = 0; i < target.frames.size(); ++i) {
      target.frames[i].confidence = confidence[i];
      own.Add(target.frames[i]);
      label_builder.Add(target.frames[i]);
      overall.Add(target.frames[i]);
    }
    target.summary = own.Build();
  }
  for (auto& [label, entry] : by_label)
    report.labels.push_back(LabelResult{label, entry.first, entry.second.Build()});
  report.overall = overall.Build();
  return report;
}

}  // namespace raven::eval
