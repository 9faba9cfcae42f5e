// The object library of multiscale nominal-frequency recognition (thesis
// 3.8, 4.6): per label several views, each a signature (signature.h), and
// per label the thresholds the coarse-to-fine matcher prunes with.
//
// Level distance d_L(x, u) between an object x and a view u: the mean
// absolute difference of their values over level L's sub-images (F of each
// plane plus, weighted, the chromaticity), each sub-image weighted by the
// view's coverage (LevelDistance).
//
// Views are templates (4.6.1: "a new set of template data is required for
// each view of a target"), several per label: sizes, rotations,
// illuminations. A view is only compared with objects of similar size in
// pixels (the larger box side, counted as at most kMaxEffectiveSizePx),
// within a factor size_tolerance: the warp to 16 px blurs a 3-pixel object
// into a blob and keeps a 12-pixel one sharp, so their signatures are not
// comparable.
//
// Thresholds (4.6: "a single threshold was chosen for each object template
// to minimize the number of mistakes"). A template here is a label, and its
// thresholds also depend on the object's SIZE BAND (octaves of the
// effective size: under 4 px, 4-7, 8-15, 16 and more): distances grow with
// size -- a 12-pixel sign keeps its detail and differs from its nearest view
// by ~0.04 where a 3-pixel blob differs by ~0.01 -- so one number for all
// sizes is either too tight at 10 m or too loose at 50 m (measured: 46-59 %
// misses at 10 m with one threshold per label).
//   kSingle:   one threshold per label and size band, the same at every
//              level (4.6).
//   kPerScale: one per label, size band and frequency scale (sub-image size
//              16, 8, 4, 2) -- thesis 5.2: "multithreshold support dependent
//              on both frequency and scale".
// An object is accepted by a view when every level's distance is within the
// label's threshold for that level (the coarse-to-fine pruning of Figure
// 3.14 lets nothing through that fails a level).
//
// Training is leave-one-out on the library's own views: each view in turn
// is the object, its own signature left out; its nearest view of each label
// gives one positive (own label) or negative (other label) sample, and the
// threshold is put inside the interval of fewest mistakes
// (LibraryBuildOptions::margin_position). kPerScale starts from kSingle's
// thresholds and refines them scale by scale (coordinate descent) only
// while that lowers the leave-one-out mistakes, so it never does worse on
// the library itself. No image outside the library is used -- in
// particular never the evaluation's test or distractor signs.
#pragma once

#include <array>
#include <filesystem>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <opencv2/core.hpp>

#include "raven/recognition/signature.h"

namespace raven::recognition {

enum class ThresholdMode : int {
  kSingle = 0,    // one threshold per label (and size band) (thesis 4.6)
  kPerScale = 1,  // one per label, size band and frequency scale (thesis 5.2)
};
std::string ThresholdModeName(ThresholdMode mode);  // "single", "per-scale"
std::optional<ThresholdMode> ParseThresholdMode(std::string_view name);

// Box sizes above this count as this (pixels): the warp to 16 px averages
// larger boxes down, so beyond twice the warp size all sizes look alike.
inline constexpr int kMaxEffectiveSizePx = 2 * kSignatureSizePx;
// The size a box is compared by: min(max(width, height), kMaxEffectiveSizePx).
int EffectiveSizePx(int width_px, int height_px);

// Size bands of the thresholds: effective size < 4, 4-7, 8-15, >= 16 px.
inline constexpr int kNumSizeBands = 4;
int SizeBand(int effective_size_px);
std::string SizeBandName(int band);  // "2-3px", "4-7px", "8-15px", "16-32px"

// One view of a label.
struct LibraryView {
  int label = 0;        // index into ObjectLibrary::labels
  Signature signature;  // the whole image's signature (with its coverage)
  int size_px = 0;      // EffectiveSizePx of the image
  std::string source;   // where it came from, e.g. "stop/view-012.png" (information only)
};

// Per label: its thresholds (level-distance units), per size band.
struct LabelThresholds {
  // kSingle: per size band, the threshold of every level.
  std::array<double, kNumSizeBands> single{};
  // kPerScale: per size band and scale index (sub-images 16, 8, 4, 2 px).
  std::array<std::array<double, kNumScales>, kNumSizeBands> per_scale{};
  // The threshold of a level of scale `scale` for an object in `band`.
  double At(ThresholdMode mode, int band, int scale) const {
    return mode == ThresholdMode::kSingle ? single[band] : per_scale[band][scale];
  }
};

// What leave-one-out training found for one label (kept in the file so that
// a library says how well it separated its own views).
struct LabelTraining {
  int views = 0;
  // Mistakes of the chosen thresholds on the leave-one-out samples.
  int single_misses = 0, single_false_alarms = 0;
  int per_scale_misses = 0, per_scale_false_alarms = 0;
};

struct ObjectLibrary {
  SignatureOptions signature;              // how every view (and every object) is signed
  double chromaticity_weight = 1.0;        // of the chromaticity in the level distance
  double size_tolerance = 1.5;             // views compared with objects within this size factor
  std::vector<std::string> labels;         // distinct, non-empty, sorted
  std::vector<LabelThresholds> thresholds; // one per label
  std::vector<LabelTraining> training;     // one per label
  std::vector<LibraryView> views;          // every view, grouped by label
  ThresholdMode default_mode = ThresholdMode::kPerScale;  // what recognizers use unless told

  // Empty when consistent (labels, thresholds and views agree, every
  // signature has its layout's size, values in [0, 1], thresholds > 0);
  // otherwise a message naming the first bad field ("views[3].signature:
  // ...").
  std::string Check() const;
  // Index of a label, or -1.
  int LabelIndex(std::string_view label) const;
};

// Per-value weights of one sub-image in the level distance: 1 / planes for
// each F, chromaticity_weight / 2 for each chromaticity (so the distance is
// mean |delta F| + chromaticity_weight * mean |delta chromaticity| over the
// sub-images).
// out must hold ValuesPerTile values.
void TileValueWeights(SignaturePlanes planes, bool chromaticity, double chromaticity_weight, float* out);

// Level distance between an object and a view (see the top of this file):
// sum over the level's tiles t of c_t sum_i w_i |a_ti - b_ti| (w from
// TileValueWeights), divided by sum_t c_t, c the view's coverage; the
// plain mean over tiles when the view's coverage is zero over the whole
// level. Precondition: same aspect class, planes and chromaticity (throws
// std::invalid_argument otherwise).
double LevelDistance(const Signature& object, const Signature& view, int level,
                     double chromaticity_weight = 1.0);

// An image given to the builder: the whole image is the object.
struct LabelledImage {
  std::string label;
  // CV_8UC3 (BGR) or CV_8UC4 (BGRA: alpha marks the object's pixels and
  // weights the sub-images; colour is used as stored, not composited).
  cv::Mat image;
  std::string source;  // where it came from (for messages and the file)
};

struct LibraryBuildOptions {
  SignatureOptions signature;  // how views and objects are signed (default: bgr planes + chromaticity)
  // Weight of the mean chromaticity difference against the mean F
  // difference in the level distance. 1: both count alike (their
  // within-sign spreads are of the same size, ~0.01-0.03); 2 and 4 traded
  // misses for false alarms on the sign evaluation without fewer mistakes.
  double chromaticity_weight = 1.0;
  // The threshold mode the library's recognizers use unless told otherwise:
  // per-scale measured fewer mistakes on the sign evaluation (README).
  ThresholdMode default_mode = ThresholdMode::kPerScale;
  // A view is compared with objects (and, in training, views) whose
  // effective size is within this factor of its own. 1.5: the library's
  // views are dense enough in size that a factor 1.5 always finds several.
  double size_tolerance = 1.5;
  // Refine kPerScale's thresholds scale by scale (coordinate descent, at
  // most this many rounds over the four scales); 0 = kSingle's at every scale.
  int per_scale_rounds = 4;
  // Where inside the interval of fewest leave-one-out mistakes the threshold
  // goes: 0 at its low end (just accepts the hardest positive: tight, best
  // at rejecting unknown objects), 1 at its high end (just rejects the
  // nearest negative), 0.5 the middle (largest margin both ways).
  double margin_position = 0.5;
  // Weight each view's sub-images by its image's alpha (coverage of the
  // object) when it has one; false: every sub-image counts fully, the
  // background included (measured worse: 37 instead of 20 misses of 100 at
  // 25 m).
  bool use_alpha = true;
  // Labels need at least this many views: leave-one-out needs two, and a
  // label with one view has no measure of its own variation.
  int min_views_per_label = 2;

  std::string Check() const;
};

// Builds a library from labelled images (any order; views are grouped by
// label and labels sorted). Throws std::invalid_argument naming the image
// (its source) when an image is empty or of another type, when a label is
// empty, has fewer than min_views_per_label images, or when options.Check()
// fails; and when there are no images.
ObjectLibrary BuildLibrary(const std::vector<LabelledImage>& images,
                           const LibraryBuildOptions& options = {});

// Reads DIR/<label>/*.png (CONTRACT "Object library and recognition"): one
// folder per label, folder name = label, every PNG in it a view (colour or
// with alpha; files sorted by name for a reproducible library). Other files
// and hidden folders are ignored. Throws std::runtime_error naming DIR or the
// file: not a folder, no label folders, a label folder without PNGs, an
// unreadable PNG.
std::vector<LabelledImage> ReadLabelledImages(const std::filesystem::path& dir);

// Re-chooses a library's thresholds from its views (what BuildLibrary does
// after computing the signatures). Exposed for tools that edit views.
void TrainThresholds(ObjectLibrary& library, const LibraryBuildOptions& options);

// One point of leave-one-out training, exposed for tests: the threshold
// inside the interval of fewest mistakes (positives accepted when <= the
// threshold, negatives rejected when above it). Infinite values are never
// accepted. margin_position as in LibraryBuildOptions. With no finite
// positive, returns the smallest positive finite value (or 1 if none) so
// that the result is usable.
struct ThresholdChoice {
  double threshold = 0;
  int misses = 0;        // positives above the threshold
  int false_alarms = 0;  // negatives at or below it
};
ThresholdChoice ChooseThreshold(std::vector<double> positives, std::vector<double> negatives,
                                double margin_position);

}  // namespace raven::recognition
