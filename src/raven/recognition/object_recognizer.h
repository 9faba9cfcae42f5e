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
// them in an object's size range, 50 left after the first level): about
// 6 us of signature and 5 us of matching, CPU time on one core
// (bench/recognition_bench.cc).
#pragma once

#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <opencv2/core.hpp>

#include "raven/recognition/object_library.h"
#include "raven/recognition/signature.h"

namespace raven::recognition {

struct RecognizerOptions {
  // Which thresholds prune: the library's default_mode unless set.
  std::optional<ThresholdMode> mode;
  // Multiplies every threshold: > 1 accepts more (fewer misses, more false
  // alarms), < 1 fewer. 1 = the thresholds leave-one-out training chose.
  double threshold_scale = 1.0;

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

 private:
  struct ClassViews {
    std::vector<int> view;       // library view index per candidate, by increasing size
    std::vector<int> size;       // the views' size_px (sorted)
    std::vector<float> values;   // candidate-major signature values
    std::vector<int> label;      // the views' labels
    std::vector<float> weights;  // candidate-major weight per value: component * coverage / coverage sum
    int stride = 0;              // values per candidate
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
  float LevelDistanceOf(const ClassViews& cls, int c, const SignatureLevel& level, const float* object) const;

  ObjectLibrary library_;
  ThresholdMode mode_ = ThresholdMode::kPerScale;
  double threshold_scale_ = 1.0;
  std::array<ClassViews, kNumAspectClasses> classes_;
  // 1 / (threshold * threshold_scale) per label, size band and scale.
  std::vector<std::array<std::array<float, kNumScales>, kNumSizeBands>> inverse_threshold_;
  int per_tile_ = 5;  // values per sub-image
  // Per-call buffers (sized once).
  SignatureWorkspace workspace_;
  Signature signature_;
  std::vector<int> candidates_;
  std::vector<float> ratio_sum_;
};

}  // namespace raven::recognition
