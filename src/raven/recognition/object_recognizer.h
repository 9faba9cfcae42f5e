// Coarse-to-fine recognition against an object library (thesis 3.8, Figure
// 3.14 "detail pruning"): the object's signature is compared level by level
// with the views of its aspect class; at every level the views whose
// distance exceeds their label's threshold (for that level's frequency scale
// in kPerScale mode) are pruned, and only the survivors are compared at the
// next, finer level. The candidate set is a variable-branch tree: the
// aspect class is the first branch, and each level keeps as many branches
// as pass it -- typically most views fall at the first, cheapest level (one
// to four sub-images) and few reach the 64 2x2 sub-images. Among the views
// that pass every level, the one with the smallest mean normalised distance
// (level distance / its threshold) names the object.
//
// Per object with the default five-sign library (1280 views; about 340 of
// them in an object's size range at 160x120, 50 left after the first
// level; 820 and 170 with the hd camera): about 5 us of signature and
// 1.2 us of matching at 160x120, 7 and 8 us at hd, CPU time on one core
// with the AVX2 kernels (bench/recognition_bench.cc; match_kernels.h).
#pragma once

#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <opencv2/core.hpp>

#include "raven/recognition/match_kernels.h"
#include "raven/recognition/object_library.h"
#include "raven/recognition/signature.h"

namespace raven::recognition {

struct RecognizerOptions {
  // Which thresholds prune: the library's default_mode unless set.
  std::optional<ThresholdMode> mode;
  // Multiplies every threshold: > 1 accepts more (fewer misses, more false
  // alarms), < 1 fewer. 1 = the thresholds leave-one-out training chose.
  double threshold_scale = 1.0;
  // Use the AVX2 + FMA match kernels when the CPU has them
  // (match_kernels.h); false: the portable ones (for comparison).
  bool use_avx2 = true;

  std::string Check() const;
};

enum class RecognitionStatus : int {
  kMatched = 0,     // a view passed every level: label is set
  kNoMatch = 1,     // every candidate was pruned at some level
  kNoTemplates = 2, // the library has no view of the object's aspect class and size
  kEmptyBox = 3,    // the box does not overlap the image
};
std::string RecognitionStatusName(RecognitionStatus status);

struct Recognition {
  RecognitionStatus status = RecognitionStatus::kEmptyBox;
  int label_index = -1;     // index into the library's labels, -1 when none
  std::string_view label;   // the label (points into the recognizer's library), empty when none
  // In [0, 1]: 1 - mean over levels of (distance / threshold) of the chosen
  // view; 0 when nothing matched.
  double score = 0;
  AspectClass aspect = AspectClass::kSquare;  // the object's aspect class
  int candidates = 0;                         // views of that class and size
  // Views still in the running after each level (coarse to fine); levels
  // beyond the class's count and after everything was pruned are 0.
  std::array<int, kNumScales> survivors{};

  // The label as CONTRACT's JSON wants it: nullopt when nothing matched.
  std::optional<std::string> LabelOrNull() const {
    return label_index < 0 ? std::nullopt : std::optional<std::string>(std::string(label));
  }
};

// Per label, the smallest threshold scale at which the label would accept
// the object: min over its views of max over levels of distance/threshold
// (infinity when it has no view of the object's class and size), in units
// of the trained factors (1 = accepted at the trained thresholds). Used for threshold
// characteristic curves (Figures 4.32-4.36): the label accepts the object at
// scale k iff margin <= k.
struct LabelMargins {
  std::vector<double> margin;  // one per label
};

class ObjectRecognizer {
 public:
  // Takes the library (validated: throws std::invalid_argument naming the
  // field when library.Check() or options.Check() fails) and precomputes
  // per view the weights of every level divided by its threshold.
  explicit ObjectRecognizer(ObjectLibrary library, const RecognizerOptions& options = {});

  // Recognises the object in box of bgr (CV_8UC3; throws
  // std::invalid_argument for another type). The box is clipped to the
  // image; out.status says kEmptyBox when nothing is left. Allocates
  // nothing once warm (after the first object of the largest box size seen).
  void Recognize(const cv::Mat& bgr, const cv::Rect& box, Recognition& out);

  // The same decision for a signature computed elsewhere (same options as
  // the library's; throws std::invalid_argument otherwise) of a box whose
  // EffectiveSizePx is size_px.
  void Recognize(const Signature& signature, int size_px, Recognition& out);

  // For the characteristic curves; allocates out once per library size.
  void Margins(const Signature& signature, int size_px, LabelMargins& out) const;
  void Margins(const cv::Mat& bgr, const cv::Rect& box, LabelMargins& out);

  const ObjectLibrary& library() const { return library_; }
  ThresholdMode mode() const { return mode_; }
  // The signature of the last Recognize/Margins call on an image.
  const Signature& last_signature() const { return signature_; }
  // Which match kernels this recognizer runs ("avx2" or "portable").
  const char* kernels() const { return kernels_->name; }

 private:
  struct ClassViews {
    std::vector<int> view;       // library view index per candidate, by increasing size
    std::vector<int> size;       // the views' size_px (sorted)
    std::vector<int> label;      // the views' labels
    // One row of stride values per candidate: per level, its signature
    // values from level_begin[l] (a multiple of 8) on, padded with zeros to
    // level_n[l] = PaddedLevelValues(tiles * values per tile) (match_kernels.h).
    MatchRow values;
    MatchRow weights;  // the same layout: component * coverage / coverage sum (0 in the padding)
    std::vector<int> level_begin, level_n;
    int stride = 0;
    // 1 / (threshold * threshold_scale) of each candidate's label, per size
    // band and scale: at (band * kNumScales + scale) * candidates + c.
    std::vector<float> inverse_threshold;
    // The coarsest level's values and weights again, value-major (value k
    // of candidate c at k * candidates + c), and each candidate's
    // 1 / threshold there per size band (band * candidates + c): every
    // candidate in the size range is compared at that level, and read from
    // the candidate-major rows (a cache line of values and one of weights
    // per candidate, 1.7 KB apart, then a dependent chain of scalar adds)
    // it took as long as the three finer levels together (measured at hd
    // sizes: 818 candidates, 10 500 cycles).
    std::vector<float> coarse_values, coarse_weights, coarse_inverse_threshold;
    int coarse_values_per_view = 0;
  };
  // The candidates [first, last) of a class whose size matches size_px.
  std::pair<int, int> SizeRange(const ClassViews& cls, int size_px) const;
  // LevelDistance of candidate c at level: sum of weight * |a - b|.
  // object: the signature's values in a row of the class's layout (PadObject).
  float LevelDistanceOf(const ClassViews& cls, int c, size_t level, const float* object) const;
  void PadObject(const ClassViews& cls, const Signature& sig, MatchRow& row) const;

  ObjectLibrary library_;
  ThresholdMode mode_ = ThresholdMode::kPerScale;
  double threshold_scale_ = 1.0;
  std::array<ClassViews, kNumAspectClasses> classes_;
  // 1 / (threshold * threshold_scale) per label, size band and scale.
  std::vector<std::array<std::array<float, kNumScales>, kNumSizeBands>> inverse_threshold_;
  int per_tile_ = 5;  // values per sub-image
  const MatchKernels* kernels_ = nullptr;
  // Per-call buffers (sized once).
  SignatureWorkspace workspace_;
  Signature signature_;
  std::vector<int> candidates_;
  std::vector<float> ratio_sum_;
  MatchRow object_row_;
};

}  // namespace raven::recognition
