#include "raven/recognition/object_recognizer.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <opencv2/core/hal/intrin.hpp>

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
    cls.stride = layout.total_tiles * per_tile_;
    for (const int v : order[a]) {
      const LibraryView& view = library_.views[v];
      const Signature& s = view.signature;
      cls.view.push_back(v);
      cls.size.push_back(view.size_px);
      cls.values.insert(cls.values.end(), s.values.begin(), s.values.end());
      cls.label.push_back(view.label);
      for (const SignatureLevel& level : layout.levels) {
        double sum = 0.0;
        for (int i = level.first_tile; i < level.first_tile + level.tiles(); ++i) sum += s.coverage[i];
        const bool uniform = !(sum > 1e-9);  // as LevelDistance: the plain mean
        if (uniform) sum = level.tiles();
        for (int i = level.first_tile; i < level.first_tile + level.tiles(); ++i) {
          const double c = uniform ? 1.0 : s.coverage[i];
          for (int p = 0; p < per_tile_; ++p) cls.weights.push_back(static_cast<float>(component[p] * c / sum));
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
        cls.coarse_values[k * count + c] = cls.values[c * cls.stride + k];
        cls.coarse_weights[k * count + c] = cls.weights[c * cls.stride + k];
      }
      for (int b = 0; b < kNumSizeBands; ++b)
        cls.coarse_inverse_threshold[b * count + c] = inverse_threshold_[cls.label[c]][b][coarse.scale];
    }
  }
  candidates_.reserve(library_.views.size());
  ratio_sum_.resize(library_.views.size());
  // Warm the signature buffers for the largest class so that the first call
  // allocates only what a large box needs.
  signature_.values.reserve(static_cast<size_t>(LayoutFor(AspectClass::kSquare).total_tiles) * per_tile_);
  signature_.coverage.reserve(LayoutFor(AspectClass::kSquare).total_tiles);
}

namespace {

// sum_i w_i |a_i - v_i|. Short sums (the coarsest level: one sub-image of 3
// to 5 values, where most views are pruned) stay scalar; longer ones run
// four lanes at a time (OpenCV universal intrinsics), since a scalar sum is
// one chain of dependent adds at about 4 cycles per value.
inline float WeightedL1(const float* w, const float* a, const float* v, int n) {
  if (n < 8) {
    float sum = 0.0f;
    for (int i = 0; i < n; ++i) sum += w[i] * std::abs(a[i] - v[i]);
    return sum;
  }
  int i = 0;
  cv::v_float32x4 acc0 = cv::v_setzero_f32(), acc1 = cv::v_setzero_f32();
  for (; i + 8 <= n; i += 8) {
    acc0 = cv::v_fma(cv::v_load(w + i), cv::v_abs(cv::v_load(a + i) - cv::v_load(v + i)), acc0);
    acc1 = cv::v_fma(cv::v_load(w + i + 4), cv::v_abs(cv::v_load(a + i + 4) - cv::v_load(v + i + 4)), acc1);
  }
  for (; i + 4 <= n; i += 4)
    acc0 = cv::v_fma(cv::v_load(w + i), cv::v_abs(cv::v_load(a + i) - cv::v_load(v + i)), acc0);
  float sum = cv::v_reduce_sum(acc0 + acc1);
  for (; i < n; ++i) sum += w[i] * std::abs(a[i] - v[i]);
  return sum;
}

// WeightedL1 times scale, or any value above 1 once the partial sum shows
// that the whole would exceed 1: the terms are never negative, so a partial
// sum only grows (float additions of non-negative terms never decrease it),
// and a candidate is pruned exactly when the full ratio would be above 1.
// A full sum adds its terms in WeightedL1's order, bit for bit.
inline float BoundedRatio(const float* w, const float* a, const float* v, int n, float scale) {
  if (n < 16) return WeightedL1(w, a, v, n) * scale;
  int i = 0;
  cv::v_float32x4 acc0 = cv::v_setzero_f32(), acc1 = cv::v_setzero_f32();
  for (; i + 16 <= n; i += 16) {
    acc0 = cv::v_fma(cv::v_load(w + i), cv::v_abs(cv::v_load(a + i) - cv::v_load(v + i)), acc0);
    acc1 = cv::v_fma(cv::v_load(w + i + 4), cv::v_abs(cv::v_load(a + i + 4) - cv::v_load(v + i + 4)), acc1);
    acc0 = cv::v_fma(cv::v_load(w + i + 8), cv::v_abs(cv::v_load(a + i + 8) - cv::v_load(v + i + 8)), acc0);
    acc1 = cv::v_fma(cv::v_load(w + i + 12), cv::v_abs(cv::v_load(a + i + 12) - cv::v_load(v + i + 12)), acc1);
    if (i + 16 < n) {
      const float partial = cv::v_reduce_sum(acc0 + acc1) * scale;
      if (partial > 1.0f) return partial;
    }
  }
  if (i + 8 <= n) {
    acc0 = cv::v_fma(cv::v_load(w + i), cv::v_abs(cv::v_load(a + i) - cv::v_load(v + i)), acc0);
    acc1 = cv::v_fma(cv::v_load(w + i + 4), cv::v_abs(cv::v_load(a + i + 4) - cv::v_load(v + i + 4)), acc1);
    i += 8;
  }
  for (; i + 4 <= n; i += 4)
    acc0 = cv::v_fma(cv::v_load(w + i), cv::v_abs(cv::v_load(a + i) - cv::v_load(v + i)), acc0);
  float sum = cv::v_reduce_sum(acc0 + acc1);
  for (; i < n; ++i) sum += w[i] * std::abs(a[i] - v[i]);
  return sum * scale;
}

}  // namespace

float ObjectRecognizer::LevelDistanceOf(const ClassViews& cls, int c, const SignatureLevel& level,
                                        const float* object) const {
  const size_t begin = static_cast<size_t>(level.first_tile) * per_tile_;
  const size_t offset = static_cast<size_t>(c) * cls.stride + begin;
  return WeightedL1(cls.weights.data() + offset, object + begin, cls.values.data() + offset,
                    level.tiles() * per_tile_);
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
    // compared: four candidates at a time over the value-major copy. Each
    // lane adds its terms in the order WeightedL1 does (its short, scalar
    // case), so the ratios are the same to the bit.
    const int n = cls.coarse_values_per_view;
    const size_t count = cls.view.size();
    const float* object = sig.values.data();
    const float* values = cls.coarse_values.data();
    const float* weights = cls.coarse_weights.data();
    const float* inverse = cls.coarse_inverse_threshold.data() + static_cast<size_t>(band) * count;
    int c = first;
#if CV_SIMD128
    alignas(16) float ratios[4];
    for (; c + 4 <= last; c += 4) {
      cv::v_float32x4 sum = cv::v_setzero_f32();
      for (int k = 0; k < n; ++k) {
        const size_t at = static_cast<size_t>(k) * count + c;
        sum = sum + cv::v_load(weights + at) * cv::v_abs(cv::v_setall_f32(object[k]) - cv::v_load(values + at));
      }
      cv::v_store(ratios, sum * cv::v_load(inverse + c));
      for (int j = 0; j < 4; ++j)
        if (ratios[j] <= 1.0f) {
          candidates_[alive++] = c + j;
          ratio_sum_[c + j] = ratios[j];
        }
    }
#endif
    for (; c < last; ++c) {
      float sum = 0.0f;
      for (int k = 0; k < n; ++k) {
        const size_t at = static_cast<size_t>(k) * count + c;
        sum += weights[at] * std::abs(object[k] - values[at]);
      }
      const float ratio = sum * inverse[c];
      if (ratio <= 1.0f) {
        candidates_[alive++] = c;
        ratio_sum_[c] = ratio;
      }
    }
    out.survivors[0] = static_cast<int>(alive);
    first_level = 1;
  } else {
    for (int c = first; c < last; ++c) {
      candidates_[c - first] = c;
      ratio_sum_[c] = 0.0f;
    }
    alive = candidates_.size();
  }
  for (size_t l = first_level; l < layout.levels.size() && alive > 0; ++l) {
    size_t kept = 0;
    const SignatureLevel& level = layout.levels[l];
    const int scale = level.scale;
    const size_t begin = static_cast<size_t>(level.first_tile) * per_tile_;
    const int n = level.tiles() * per_tile_;
    const float* object = sig.values.data() + begin;
    const float* weights = cls.weights.data() + begin;
    const float* values = cls.values.data() + begin;
    for (size_t i = 0; i < alive; ++i) {
      const int c = candidates_[i];
      const size_t offset = static_cast<size_t>(c) * cls.stride;
      const float ratio =
          BoundedRatio(weights + offset, object, values + offset, n, inverse_threshold_[cls.label[c]][band][scale]);
      if (ratio <= 1.0f) {
        candidates_[kept++] = c;
        ratio_sum_[c] += ratio;
      }
    }
    alive = kept;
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
  for (int c = first; c < last; ++c) {
    double worst = 0.0;
    for (const SignatureLevel& level : layout.levels)
      worst = std::max(worst, static_cast<double>(LevelDistanceOf(cls, c, level, sig.values.data()) *
                                                  inverse_threshold_[cls.label[c]][band][level.scale]));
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
