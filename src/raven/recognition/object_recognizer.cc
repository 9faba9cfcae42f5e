#include "raven/recognition/object_recognizer.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace raven::recognition {

std::string RecognizerOptions::Check() const {
  if (mode && *mode != ThresholdMode::kSingle && *mode != ThresholdMode::kPerScale)
    return "mode: unknown threshold mode";
  if (!(threshold_scale > 0.0) || !std::isfinite(threshold_scale))
    return "threshold_scale: must be finite and > 0, got " + std::to_string(threshold_scale);
  return {};
}

std::string RecognitionStatusName(RecognitionStatus status) {
  switch (status) {
    case RecognitionStatus::kMatched: return "matched";
    case RecognitionStatus::kNoMatch: return "no-match";
    case RecognitionStatus::kNoTemplates: return "no-templates";
    case RecognitionStatus::kEmptyBox: return "empty-box";
  }
  return "?";
}

ObjectRecognizer::ObjectRecognizer(ObjectLibrary library, const RecognizerOptions& options)
    : library_(std::move(library)) {
  if (const std::string e = options.Check(); !e.empty())
    throw std::invalid_argument("recognizer options: " + e);
  if (const std::string e = library_.Check(); !e.empty())
    throw std::invalid_argument("object library: " + e);
  mode_ = options.mode.value_or(library_.default_mode);
  threshold_scale_ = options.threshold_scale;
  kernels_ = options.use_avx2 ? &BestMatchKernels() : &PortableMatchKernels();
  per_tile_ = ValuesPerTile(library_.signature.planes, library_.signature.chromaticity);
  float component[8];
  TileValueWeights(library_.signature.planes, library_.signature.chromaticity, library_.chromaticity_weight,
                   component);

  // Views per aspect class, sorted by size so that the views of an
  // object's size are one contiguous range.
  std::array<std::vector<int>, kNumAspectClasses> order;
  for (size_t v = 0; v < library_.views.size(); ++v)
    order[static_cast<int>(library_.views[v].signature.aspect)].push_back(static_cast<int>(v));
  for (int a = 0; a < kNumAspectClasses; ++a) {
    std::stable_sort(order[a].begin(), order[a].end(),
                     [&](int x, int y) { return library_.views[x].size_px < library_.views[y].size_px; });
    ClassViews& cls = classes_[a];
    const SignatureLayout& layout = LayoutFor(static_cast<AspectClass>(a));
    for (const SignatureLevel& level : layout.levels) {
      cls.level_begin.push_back(cls.stride);
      cls.level_n.push_back(PaddedLevelValues(level.tiles() * per_tile_));
      cls.stride += LevelRowSpan(level.tiles() * per_tile_);
    }
    cls.values.assign(order[a].size() * cls.stride, 0.0f);
    cls.weights.assign(order[a].size() * cls.stride, 0.0f);
    for (size_t c = 0; c < order[a].size(); ++c) {
      const LibraryView& view = library_.views[order[a][c]];
      const Signature& s = view.signature;
      cls.view.push_back(order[a][c]);
      cls.size.push_back(view.size_px);
      cls.label.push_back(view.label);
      float* values = cls.values.data() + c * cls.stride;
      float* weights = cls.weights.data() + c * cls.stride;
      for (size_t l = 0; l < layout.levels.size(); ++l) {
        const SignatureLevel& level = layout.levels[l];
        double sum = 0.0;
        for (int i = level.first_tile; i < level.first_tile + level.tiles(); ++i) sum += s.coverage[i];
        const bool uniform = !(sum > 1e-9);  // as LevelDistance: the plain mean
        if (uniform) sum = level.tiles();
        int k = cls.level_begin[l];
        for (int i = level.first_tile; i < level.first_tile + level.tiles(); ++i) {
          const double cover = uniform ? 1.0 : s.coverage[i];
          for (int p = 0; p < per_tile_; ++p, ++k) {
            values[k] = s.values[static_cast<size_t>(i) * per_tile_ + p];
            weights[k] = static_cast<float>(component[p] * cover / sum);
          }
        }
      }
    }
  }
  // 1 / threshold per label, size band and scale, for the chosen mode.
  inverse_threshold_.resize(library_.labels.size());
  for (size_t t = 0; t < library_.labels.size(); ++t)
    for (int b = 0; b < kNumSizeBands; ++b)
      for (int sc = 0; sc < kNumScales; ++sc)
        inverse_threshold_[t][b][sc] =
            static_cast<float>(1.0 / (library_.thresholds[t].At(mode_, b, sc) * threshold_scale_));
  // The coarsest level again, value-major (see ClassViews), with each
  // candidate's 1 / threshold per size band beside it.
  for (int a = 0; a < kNumAspectClasses; ++a) {
    ClassViews& cls = classes_[a];
    const SignatureLevel& coarse = LayoutFor(static_cast<AspectClass>(a)).levels.front();
    const size_t count = cls.view.size();
    cls.coarse_values_per_view = coarse.tiles() * per_tile_;
    const int n = cls.coarse_values_per_view;
    cls.coarse_values.resize(count * n);
    cls.coarse_weights.resize(count * n);
    cls.coarse_inverse_threshold.resize(count * kNumSizeBands);
    for (size_t c = 0; c < count; ++c) {
      for (int k = 0; k < n; ++k) {
        cls.coarse_values[k * count + c] = cls.values[c * cls.stride + cls.level_begin[0] + k];
        cls.coarse_weights[k * count + c] = cls.weights[c * cls.stride + cls.level_begin[0] + k];
      }
      for (int b = 0; b < kNumSizeBands; ++b)
        cls.coarse_inverse_threshold[b * count + c] = inverse_threshold_[cls.label[c]][b][coarse.scale];
    }
    cls.inverse_threshold.resize(count * kNumSizeBands * kNumScales);
    for (size_t c = 0; c < count; ++c)
      for (int b = 0; b < kNumSizeBands; ++b)
        for (int sc = 0; sc < kNumScales; ++sc)
          cls.inverse_threshold[(static_cast<size_t>(b) * kNumScales + sc) * count + c] =
              inverse_threshold_[cls.label[c]][b][sc];
  }
  candidates_.reserve(library_.views.size());
  ratio_sum_.resize(library_.views.size());
  int widest = 0;
  for (const ClassViews& cls : classes_) widest = std::max(widest, cls.stride);
  object_row_.resize(widest);
  // Warm the signature buffers for the largest class so that the first call
  // allocates only what a large box needs.
  signature_.values.reserve(static_cast<size_t>(LayoutFor(AspectClass::kSquare).total_tiles) * per_tile_);
  signature_.coverage.reserve(LayoutFor(AspectClass::kSquare).total_tiles);
}

float ObjectRecognizer::LevelDistanceOf(const ClassViews& cls, int c, size_t level, const float* object) const {
  const size_t offset = static_cast<size_t>(c) * cls.stride + cls.level_begin[level];
  return kernels_->weighted_l1(cls.weights.data() + offset, object + cls.level_begin[level],
                               cls.values.data() + offset, cls.level_n[level]);
}

void ObjectRecognizer::PadObject(const ClassViews& cls, const Signature& sig, MatchRow& row) const {
  const SignatureLayout& layout = LayoutFor(sig.aspect);
  if (row.size() < static_cast<size_t>(cls.stride)) row.resize(cls.stride);
  std::fill(row.begin(), row.begin() + cls.stride, 0.0f);
  for (size_t l = 0; l < layout.levels.size(); ++l) {
    const SignatureLevel& level = layout.levels[l];
    const auto first = sig.values.begin() + static_cast<ptrdiff_t>(level.first_tile) * per_tile_;
    std::copy(first, first + level.tiles() * per_tile_, row.begin() + cls.level_begin[l]);
  }
}

void ObjectRecognizer::Recognize(const cv::Mat& bgr, const cv::Rect& box, Recognition& out) {
  if (bgr.type() != CV_8UC3)
    throw std::invalid_argument("ObjectRecognizer::Recognize: image must be CV_8UC3 (BGR)");
  const cv::Rect clipped = box & cv::Rect(0, 0, bgr.cols, bgr.rows);
  if (clipped.width < 1 || clipped.height < 1) {
    out = Recognition{};
    out.status = RecognitionStatus::kEmptyBox;
    return;
  }
  ComputeSignature(bgr, cv::Mat(), clipped, library_.signature, workspace_, signature_);
  Recognize(signature_, EffectiveSizePx(clipped.width, clipped.height), out);
}

std::pair<int, int> ObjectRecognizer::SizeRange(const ClassViews& cls, int size_px) const {
  // Views u with u <= s * tol and s <= u * tol, i.e. u in [s / tol, s * tol].
  const double tol = library_.size_tolerance + 1e-9;
  const auto lo = std::lower_bound(cls.size.begin(), cls.size.end(), size_px / tol);
  const auto hi = std::upper_bound(cls.size.begin(), cls.size.end(), size_px * tol);
  return {static_cast<int>(lo - cls.size.begin()), static_cast<int>(hi - cls.size.begin())};
}

void ObjectRecognizer::Recognize(const Signature& sig, int size_px, Recognition& out) {
  if (sig.planes != library_.signature.planes || sig.chromaticity != library_.signature.chromaticity)
    throw std::invalid_argument("ObjectRecognizer::Recognize: signature options differ from the library's");
  out.status = RecognitionStatus::kNoMatch;
  out.label_index = -1;
  out.label = {};
  out.score = 0.0;
  out.aspect = sig.aspect;
  out.survivors.fill(0);
  const ClassViews& cls = classes_[static_cast<int>(sig.aspect)];
  const auto [first, last] = SizeRange(cls, size_px);
  out.candidates = last - first;
  if (first == last) {
    out.status = RecognitionStatus::kNoTemplates;
    return;
  }
  const SignatureLayout& layout = LayoutFor(sig.aspect);
  candidates_.resize(last - first);
  const int band = SizeBand(size_px);
  size_t alive = 0;
  size_t first_level = 0;
  if (cls.coarse_values_per_view < 8) {
    // The coarsest level, where every candidate in the size range is
    // compared: several candidates at a time over the value-major copy.
    const size_t count = cls.view.size();
    alive = static_cast<size_t>(kernels_->coarse_level(
        cls.coarse_weights.data(), cls.coarse_values.data(),
        cls.coarse_inverse_threshold.data() + static_cast<size_t>(band) * count, count, sig.values.data(),
        cls.coarse_values_per_view, first, last, candidates_.data(), ratio_sum_.data()));
    out.survivors[0] = static_cast<int>(alive);
    first_level = 1;
  } else {
    for (int c = first; c < last; ++c) {
      candidates_[c - first] = c;
      ratio_sum_[c] = 0.0f;
    }
    alive = candidates_.size();
  }
  if (first_level < layout.levels.size() && alive > 0) PadObject(cls, sig, object_row_);
  for (size_t l = first_level; l < layout.levels.size() && alive > 0; ++l) {
    const size_t begin = cls.level_begin[l];
    const float* inverse =
        cls.inverse_threshold.data() + (static_cast<size_t>(band) * kNumScales + layout.levels[l].scale) * cls.view.size();
    alive = static_cast<size_t>(kernels_->prune_level(cls.weights.data() + begin, cls.values.data() + begin,
                                                      cls.stride, object_row_.data() + begin, cls.level_n[l], inverse,
                                                      candidates_.data(), static_cast<int>(alive), ratio_sum_.data()));
    out.survivors[l] = static_cast<int>(alive);
  }
  if (alive == 0) return;
  int best = candidates_[0];
  for (size_t i = 1; i < alive; ++i)
    if (ratio_sum_[candidates_[i]] < ratio_sum_[best]) best = candidates_[i];
  const LibraryView& view = library_.views[cls.view[best]];
  out.status = RecognitionStatus::kMatched;
  out.label_index = view.label;
  out.label = library_.labels[view.label];
  out.score = std::clamp(1.0 - ratio_sum_[best] / static_cast<double>(layout.levels.size()), 0.0, 1.0);
}

void ObjectRecognizer::Margins(const Signature& sig, int size_px, LabelMargins& out) const {
  out.margin.assign(library_.labels.size(), std::numeric_limits<double>::infinity());
  if (sig.planes != library_.signature.planes || sig.chromaticity != library_.signature.chromaticity)
    throw std::invalid_argument("ObjectRecognizer::Margins: signature options differ from the library's");
  const ClassViews& cls = classes_[static_cast<int>(sig.aspect)];
  const SignatureLayout& layout = LayoutFor(sig.aspect);
  const auto [first, last] = SizeRange(cls, size_px);
  const int band = SizeBand(size_px);
  MatchRow row;
  PadObject(cls, sig, row);
  for (int c = first; c < last; ++c) {
    double worst = 0.0;
    for (size_t l = 0; l < layout.levels.size(); ++l)
      worst = std::max(worst, static_cast<double>(LevelDistanceOf(cls, c, l, row.data()) *
                                                  inverse_threshold_[cls.label[c]][band][layout.levels[l].scale]));
    // Margins are in units of the UNSCALED thresholds.
    worst *= threshold_scale_;
    const int label = library_.views[cls.view[c]].label;
    out.margin[label] = std::min(out.margin[label], worst);
  }
}

void ObjectRecognizer::Margins(const cv::Mat& bgr, const cv::Rect& box, LabelMargins& out) {
  if (bgr.type() != CV_8UC3)
    throw std::invalid_argument("ObjectRecognizer::Margins: image must be CV_8UC3 (BGR)");
  const cv::Rect clipped = box & cv::Rect(0, 0, bgr.cols, bgr.rows);
  if (clipped.width < 1 || clipped.height < 1) {
    out.margin.assign(library_.labels.size(), std::numeric_limits<double>::infinity());
    return;
  }
  ComputeSignature(bgr, cv::Mat(), clipped, library_.signature, workspace_, signature_);
  Margins(signature_, EffectiveSizePx(clipped.width, clipped.height), out);
}

}  // namespace raven::recognition
