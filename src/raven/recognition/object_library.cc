#include "raven/recognition/object_library.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace raven::recognition {
namespace {

namespace fs = std::filesystem;

constexpr double kInf = std::numeric_limits<double>::infinity();

std::string Num(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.6g", v);
  return buffer;
}

std::string CheckSignature(const Signature& s, SignaturePlanes planes, bool chromaticity) {
  const int c = static_cast<int>(s.aspect);
  if (c < 0 || c >= kNumAspectClasses) return "aspect: unknown class " + std::to_string(c);
  if (s.planes != planes)
    return "planes: " + SignaturePlanesName(s.planes) + " differs from the library's " +
           SignaturePlanesName(planes);
  if (s.chromaticity != chromaticity)
    return std::string("chromaticity: ") + (s.chromaticity ? "present" : "absent") + " unlike the library's";
  const SignatureLayout& layout = LayoutFor(s.aspect);
  const size_t n = static_cast<size_t>(layout.total_tiles) * ValuesPerTile(planes, chromaticity);
  if (s.values.size() != n)
    return "values: expected " + std::to_string(n) + " numbers for aspect " +
           AspectClassName(s.aspect) + ", got " + std::to_string(s.values.size());
  if (s.coverage.size() != static_cast<size_t>(layout.total_tiles))
    return "coverage: expected " + std::to_string(layout.total_tiles) + " numbers, got " +
           std::to_string(s.coverage.size());
  for (size_t i = 0; i < s.values.size(); ++i)
    if (!(s.values[i] >= 0.0f && s.values[i] <= 1.0f))
      return "values[" + std::to_string(i) + "]: must be in [0, 1], got " + Num(s.values[i]);
  for (size_t i = 0; i < s.coverage.size(); ++i)
    if (!(s.coverage[i] >= 0.0f && s.coverage[i] <= 1.0f))
      return "coverage[" + std::to_string(i) + "]: must be in [0, 1], got " + Num(s.coverage[i]);
  return {};
}

// All level distances of a pair (same class and planes), into out[level].
void LevelDistances(const Signature& object, const Signature& view, double chromaticity_weight, double* out) {
  const SignatureLayout& layout = LayoutFor(view.aspect);
  for (size_t l = 0; l < layout.levels.size(); ++l)
    out[l] = LevelDistance(object, view, static_cast<int>(l), chromaticity_weight);
}

// The pairs training looks at: per object view v, every other view u of
// the same aspect class whose size is within the tolerance, with the level
// distances d_L(object v, view u) (not symmetric: u's coverage weighs).
struct PairCache {
  std::vector<std::vector<int>> other;                           // per v: the views u
  std::vector<std::vector<std::array<float, kNumScales>>> dist;  // per v, per u: by level index
};

bool SizesCompatible(int a, int b, double tolerance) {
  return a <= b * tolerance + 1e-9 && b <= a * tolerance + 1e-9;
}

PairCache ComputePairs(const ObjectLibrary& lib) {
  const size_t n = lib.views.size();
  PairCache c;
  c.other.resize(n);
  c.dist.resize(n);
  double d[kNumScales];
  for (size_t v = 0; v < n; ++v)
    for (size_t u = 0; u < n; ++u) {
      if (u == v) continue;
      const LibraryView& a = lib.views[v];
      const LibraryView& b = lib.views[u];
      if (a.signature.aspect != b.signature.aspect || !SizesCompatible(a.size_px, b.size_px, lib.size_tolerance))
        continue;
      LevelDistances(a.signature, b.signature, lib.chromaticity_weight, d);
      std::array<float, kNumScales> f{};
      for (int l = 0; l < kNumScales; ++l) f[l] = static_cast<float>(d[l]);
      c.other[v].push_back(static_cast<int>(u));
      c.dist[v].push_back(f);
    }
  return c;
}

// Per object view v and label t: the smallest over the views u of t that
// v is compared with of max_L d_L(v, u) / threshold[t][scale(L)] -- the
// factor by which the thresholds would have to grow for t to accept v.
void Margins(const ObjectLibrary& lib, const PairCache& pairs, ThresholdMode mode,
             std::vector<std::vector<double>>& per_label) {
  const size_t n = lib.views.size();
  per_label.assign(lib.labels.size(), std::vector<double>(n, kInf));
  for (size_t v = 0; v < n; ++v) {
    const SignatureLayout& layout = LayoutFor(lib.views[v].signature.aspect);
    const int band = SizeBand(lib.views[v].size_px);
    for (size_t i = 0; i < pairs.other[v].size(); ++i) {
      const int t = lib.views[pairs.other[v][i]].label;
      double worst = 0.0;
      for (size_t l = 0; l < layout.levels.size(); ++l)
        worst = std::max(worst, pairs.dist[v][i][l] / lib.thresholds[t].At(mode, band, layout.levels[l].scale));
      per_label[t][v] = std::min(per_label[t][v], worst);
    }
  }
}

// Coordinate descent on scale sc: with the other scales' thresholds fixed,
// the critical value for object v and label t is the smallest level
// distance at scale sc over the views u of t that pass every other level
// (0 when u's aspect class has no level of that scale).
void CriticalValues(const ObjectLibrary& lib, const PairCache& pairs, int sc,
                    std::vector<std::vector<double>>& per_label) {
  const size_t n = lib.views.size();
  per_label.assign(lib.labels.size(), std::vector<double>(n, kInf));
  for (size_t v = 0; v < n; ++v) {
    const SignatureLayout& layout = LayoutFor(lib.views[v].signature.aspect);
    const int band = SizeBand(lib.views[v].size_px);
    for (size_t i = 0; i < pairs.other[v].size(); ++i) {
      const int t = lib.views[pairs.other[v][i]].label;
      bool others_pass = true;
      double critical = 0.0;
      for (size_t l = 0; l < layout.levels.size(); ++l) {
        const int s = layout.levels[l].scale;
        const double d = pairs.dist[v][i][l];
        if (s == sc) critical = std::max(critical, d);
        else if (d > lib.thresholds[t].per_scale[band][s]) others_pass = false;
      }
      if (others_pass) per_label[t][v] = std::min(per_label[t][v], critical);
    }
  }
}

struct Samples {
  std::vector<double> positives, negatives;
};

// The samples of one label among the object views of one size band.
Samples SplitSamples(const ObjectLibrary& lib, const std::vector<double>& values, int label, int band) {
  Samples s;
  for (size_t v = 0; v < lib.views.size(); ++v)
    if (SizeBand(lib.views[v].size_px) == band)
      (lib.views[v].label == label ? s.positives : s.negatives).push_back(values[v]);
  return s;
}

}  // namespace

int EffectiveSizePx(int width_px, int height_px) {
  return std::min(std::max(width_px, height_px), kMaxEffectiveSizePx);
}

int SizeBand(int effective_size_px) {
  if (effective_size_px < 4) return 0;
  if (effective_size_px < 8) return 1;
  if (effective_size_px < 16) return 2;
  return 3;
}

std::string SizeBandName(int band) {
  static const char* names[kNumSizeBands] = {"2-3px", "4-7px", "8-15px", "16-32px"};
  return band >= 0 && band < kNumSizeBands ? names[band] : "?";
}

std::string ThresholdModeName(ThresholdMode mode) {
  return mode == ThresholdMode::kSingle ? "single" : "per-scale";
}

std::optional<ThresholdMode> ParseThresholdMode(std::string_view name) {
  if (name == "single") return ThresholdMode::kSingle;
  if (name == "per-scale") return ThresholdMode::kPerScale;
  return std::nullopt;
}

int ObjectLibrary::LabelIndex(std::string_view label) const {
  for (size_t i = 0; i < labels.size(); ++i)
    if (labels[i] == label) return static_cast<int>(i);
  return -1;
}

std::string ObjectLibrary::Check() const {
  if (const std::string e = signature.Check(); !e.empty()) return "signature." + e;
  if (labels.empty()) return "labels: empty";
  for (size_t i = 0; i < labels.size(); ++i) {
    if (labels[i].empty()) return "labels[" + std::to_string(i) + "]: empty";
    if (i > 0 && !(labels[i - 1] < labels[i]))
      return "labels[" + std::to_string(i) + "]: '" + labels[i] + "' not sorted or repeated";
  }
  if (thresholds.size() != labels.size())
    return "thresholds: expected " + std::to_string(labels.size()) + " (one per label), got " +
           std::to_string(thresholds.size());
  if (training.size() != labels.size())
    return "training: expected " + std::to_string(labels.size()) + " (one per label), got " +
           std::to_string(training.size());
  for (size_t i = 0; i < thresholds.size(); ++i) {
    const auto ok = [](double t) { return std::isfinite(t) && t > 0.0; };
    for (int b = 0; b < kNumSizeBands; ++b) {
      const std::string where = "thresholds[" + std::to_string(i) + "]";
      if (!ok(thresholds[i].single[b]))
        return where + ".single[" + std::to_string(b) + "]: must be finite and > 0, got " + Num(thresholds[i].single[b]);
      for (int s = 0; s < kNumScales; ++s)
        if (!ok(thresholds[i].per_scale[b][s]))
          return where + ".per_scale[" + std::to_string(b) + "][" + std::to_string(s) +
                 "]: must be finite and > 0, got " + Num(thresholds[i].per_scale[b][s]);
    }
  }
  if (views.empty()) return "views: empty";
  std::vector<int> count(labels.size(), 0);
  for (size_t i = 0; i < views.size(); ++i) {
    const LibraryView& v = views[i];
    if (v.label < 0 || v.label >= static_cast<int>(labels.size()))
      return "views[" + std::to_string(i) + "].label: index " + std::to_string(v.label) +
             " outside the " + std::to_string(labels.size()) + " labels";
    if (const std::string e = CheckSignature(v.signature, signature.planes, signature.chromaticity); !e.empty())
      return "views[" + std::to_string(i) + "].signature." + e;
    if (v.size_px < 1 || v.size_px > kMaxEffectiveSizePx)
      return "views[" + std::to_string(i) + "].size_px: must be in [1, " + std::to_string(kMaxEffectiveSizePx) +
             "], got " + std::to_string(v.size_px);

    ++count[v.label];
  }
  for (size_t i = 0; i < labels.size(); ++i)
    if (count[i] == 0) return "labels[" + std::to_string(i) + "]: '" + labels[i] + "' has no views";
  if (default_mode != ThresholdMode::kSingle && default_mode != ThresholdMode::kPerScale)
    return "default_mode: unknown";
  if (!(chromaticity_weight >= 0.0 && chromaticity_weight <= 100.0))
    return "chromaticity_weight: must be in [0, 100], got " + Num(chromaticity_weight);
  if (!(size_tolerance >= 1.0 && size_tolerance <= 100.0))
    return "size_tolerance: must be in [1, 100], got " + Num(size_tolerance);
  return {};
}

void TileValueWeights(SignaturePlanes planes, bool chromaticity, double chromaticity_weight, float* out) {
  const int p = PlaneCount(planes);
  for (int i = 0; i < p; ++i) out[i] = static_cast<float>(1.0 / p);
  if (chromaticity) out[p] = out[p + 1] = static_cast<float>(0.5 * chromaticity_weight);
}

double LevelDistance(const Signature& object, const Signature& view, int level, double chromaticity_weight) {
  if (object.aspect != view.aspect || object.planes != view.planes || object.chromaticity != view.chromaticity)
    throw std::invalid_argument("LevelDistance: signatures of different aspect classes, planes or chromaticity");
  const SignatureLayout& layout = LayoutFor(view.aspect);
  if (level < 0 || level >= static_cast<int>(layout.levels.size()))
    throw std::invalid_argument("LevelDistance: level " + std::to_string(level) + " outside the " +
                                std::to_string(layout.levels.size()) + " levels");
  const SignatureLevel& lv = layout.levels[level];
  const int per_tile = ValuesPerTile(view.planes, view.chromaticity);
  float w[8];
  TileValueWeights(view.planes, view.chromaticity, chromaticity_weight, w);
  double weighted = 0.0, weights = 0.0, plain = 0.0;
  for (int t = lv.first_tile; t < lv.first_tile + lv.tiles(); ++t) {
    double sum = 0.0;
    for (int p = 0; p < per_tile; ++p) {
      const size_t i = static_cast<size_t>(t) * per_tile + p;
      sum += w[p] * std::abs(static_cast<double>(object.values[i]) - view.values[i]);
    }
    weighted += view.coverage[t] * sum;
    weights += view.coverage[t];
    plain += sum;
  }
  if (weights > 1e-9) return weighted / weights;
  return plain / lv.tiles();
}

std::string LibraryBuildOptions::Check() const {
  if (const std::string e = signature.Check(); !e.empty()) return "signature." + e;
  if (!(chromaticity_weight >= 0.0 && chromaticity_weight <= 100.0))
    return "chromaticity_weight: must be in [0, 100], got " + Num(chromaticity_weight);
  if (!(margin_position >= 0.0 && margin_position <= 1.0))
    return "margin_position: must be in [0, 1], got " + Num(margin_position);
  if (!(size_tolerance >= 1.0 && size_tolerance <= 100.0))
    return "size_tolerance: must be in [1, 100], got " + Num(size_tolerance);
  if (per_scale_rounds < 0 || per_scale_rounds > 100)
    return "per_scale_rounds: must be in [0, 100], got " + std::to_string(per_scale_rounds);
  if (min_views_per_label < 2)
    return "min_views_per_label: must be >= 2 (leave-one-out), got " +
           std::to_string(min_views_per_label);
  return {};
}

ThresholdChoice ChooseThreshold(std::vector<double> positives, std::vector<double> negatives,
                                double margin_position) {
  struct Point {
    double value;
    bool positive;
  };
  std::vector<Point> points;
  int infinite_positives = 0;
  for (double v : positives) {
    if (std::isfinite(v)) points.push_back({v, true});
    else ++infinite_positives;
  }
  for (double v : negatives)
    if (std::isfinite(v)) points.push_back({v, false});
  std::sort(points.begin(), points.end(),
            [](const Point& a, const Point& b) { return a.value < b.value; });
  const int total_positives = static_cast<int>(positives.size());

  ThresholdChoice best;
  if (points.empty()) {
    best.threshold = 1.0;
    best.misses = total_positives;
    return best;
  }
  // The threshold sits in a gap between consecutive distinct values
  // (accepting everything up to the gap's low end). Gap i runs from
  // points[i] to the next larger value; the last gap is open above.
  // Before all points: accept nothing.
  int accepted_pos = 0, accepted_neg = 0;
  int best_mistakes = total_positives;  // accept nothing
  double best_gap = -1.0;
  size_t best_end = 0;                  // index of the first point above the chosen gap
  bool best_none = true;
  for (size_t i = 0; i < points.size();) {
    size_t j = i;
    while (j < points.size() && points[j].value == points[i].value) {
      (points[j].positive ? accepted_pos : accepted_neg)++;
      ++j;
    }
    const int mistakes = (total_positives - accepted_pos) + accepted_neg;
    const double gap = j < points.size() ? points[j].value - points[i].value : kInf;
    if (mistakes < best_mistakes || (mistakes == best_mistakes && !best_none && gap > best_gap) ||
        (mistakes == best_mistakes && best_none && accepted_pos > 0)) {
      best_mistakes = mistakes;
      best_gap = gap;
      best_end = j;
      best_none = false;
      best.misses = total_positives - accepted_pos;
      best.false_alarms = accepted_neg;
    }
    i = j;
  }
  if (best_none) {
    // Nothing beats accepting nothing: a threshold below every value.
    best.threshold = points.front().value * 0.5;
    if (!(best.threshold > 0.0)) best.threshold = 1e-6;
    best.misses = total_positives;
    best.false_alarms = 0;
    return best;
  }
  const double low = points[best_end - 1].value;
  if (best_end < points.size()) {
    best.threshold = low + margin_position * (points[best_end].value - low);
  } else {
    // Open above: no negative above the positives. Headroom proportional to
    // the value, the same margin rule.
    best.threshold = low * (1.0 + margin_position);
  }
  if (!(best.threshold > 0.0)) best.threshold = 1e-6;
  return best;
}

void TrainThresholds(ObjectLibrary& lib, const LibraryBuildOptions& options) {
  if (const std::string e = options.Check(); !e.empty())
    throw std::invalid_argument("library build options: " + e);
  lib.size_tolerance = options.size_tolerance;
  const size_t labels = lib.labels.size();
  lib.thresholds.assign(labels, {});
  lib.training.assign(labels, {});
  for (const LibraryView& v : lib.views) ++lib.training[v.label].views;
  const PairCache pairs = ComputePairs(lib);

  // kSingle: with unit thresholds the margins are the raw distances.
  for (LabelThresholds& t : lib.thresholds) {
    t.single.fill(1.0);
    for (auto& band : t.per_scale) band.fill(1.0);
  }
  std::vector<std::vector<double>> margins;
  Margins(lib, pairs, ThresholdMode::kSingle, margins);
  std::vector<std::array<int, kNumSizeBands>> mistakes(labels);
  std::vector<std::array<bool, kNumSizeBands>> trained(labels);
  for (size_t t = 0; t < labels; ++t)
    for (int b = 0; b < kNumSizeBands; ++b) {
      const Samples s = SplitSamples(lib, margins[t], static_cast<int>(t), b);
      trained[t][b] = !s.positives.empty();
      if (!trained[t][b]) continue;
      const ThresholdChoice c = ChooseThreshold(s.positives, s.negatives, options.margin_position);
      lib.thresholds[t].single[b] = c.threshold;
      mistakes[t][b] = c.misses + c.false_alarms;
      lib.training[t].single_misses += c.misses;
      lib.training[t].single_false_alarms += c.false_alarms;
    }
  // A band with no view of the label borrows the nearest trained band's
  // threshold (an object of that size is then judged like its neighbours).
  for (size_t t = 0; t < labels; ++t)
    for (int b = 0; b < kNumSizeBands; ++b) {
      if (trained[t][b]) continue;
      for (int d = 1; d < kNumSizeBands; ++d) {
        if (b - d >= 0 && trained[t][b - d]) {
          lib.thresholds[t].single[b] = lib.thresholds[t].single[b - d];
          break;
        }
        if (b + d < kNumSizeBands && trained[t][b + d]) {
          lib.thresholds[t].single[b] = lib.thresholds[t].single[b + d];
          break;
        }
      }
    }

  // kPerScale: start from kSingle, then scale by scale while it helps.
  for (size_t t = 0; t < labels; ++t) {
    for (int b = 0; b < kNumSizeBands; ++b) lib.thresholds[t].per_scale[b].fill(lib.thresholds[t].single[b]);
    lib.training[t].per_scale_misses = lib.training[t].single_misses;
    lib.training[t].per_scale_false_alarms = lib.training[t].single_false_alarms;
  }
  for (int round = 0; round < options.per_scale_rounds; ++round) {
    bool changed = false;
    for (int sc = 0; sc < kNumScales; ++sc) {
      CriticalValues(lib, pairs, sc, margins);
      for (size_t t = 0; t < labels; ++t)
        for (int b = 0; b < kNumSizeBands; ++b) {
          if (!trained[t][b]) continue;
          const Samples s = SplitSamples(lib, margins[t], static_cast<int>(t), b);
          const ThresholdChoice c = ChooseThreshold(s.positives, s.negatives, options.margin_position);
          // Only strict improvements: the chosen interval moves with the
          // other scales, and ties would let the thresholds wander.
          if (c.misses + c.false_alarms < mistakes[t][b]) {
            lib.thresholds[t].per_scale[b][sc] = c.threshold;
            mistakes[t][b] = c.misses + c.false_alarms;
            changed = true;
          }
        }
    }
    if (!changed) break;
  }
  // Per-scale mistakes as finally trained.
  Margins(lib, pairs, ThresholdMode::kPerScale, margins);
  for (size_t t = 0; t < labels; ++t) {
    lib.training[t].per_scale_misses = lib.training[t].per_scale_false_alarms = 0;
    for (int b = 0; b < kNumSizeBands; ++b) {
      if (!trained[t][b]) {
        // Borrow like kSingle.
        for (int d = 1; d < kNumSizeBands; ++d) {
          if (b - d >= 0 && trained[t][b - d]) {
            lib.thresholds[t].per_scale[b] = lib.thresholds[t].per_scale[b - d];
            break;
          }
          if (b + d < kNumSizeBands && trained[t][b + d]) {
            lib.thresholds[t].per_scale[b] = lib.thresholds[t].per_scale[b + d];
            break;
          }
        }
        continue;
      }
      const Samples s = SplitSamples(lib, margins[t], static_cast<int>(t), b);
      for (double v : s.positives) lib.training[t].per_scale_misses += v > 1.0 ? 1 : 0;
      for (double v : s.negatives) lib.training[t].per_scale_false_alarms += v <= 1.0 ? 1 : 0;
    }
  }
}

ObjectLibrary BuildLibrary(const std::vector<LabelledImage>& images,
                           const LibraryBuildOptions& options) {
  if (const std::string e = options.Check(); !e.empty())
    throw std::invalid_argument("library build options: " + e);
  if (images.empty()) throw std::invalid_argument("BuildLibrary: no images");
  ObjectLibrary lib;
  lib.signature = options.signature;
  lib.chromaticity_weight = options.chromaticity_weight;
  lib.size_tolerance = options.size_tolerance;
  lib.default_mode = options.default_mode;
  std::map<std::string, std::vector<const LabelledImage*>> by_label;
  for (const LabelledImage& im : images) {
    if (im.label.empty()) throw std::invalid_argument(im.source + ": empty label");
    by_label[im.label].push_back(&im);
  }
  SignatureWorkspace ws;
  cv::Mat bgr, alpha;
  for (const auto& [label, list] : by_label) {
    if (static_cast<int>(list.size()) < options.min_views_per_label)
      throw std::invalid_argument("label '" + label + "': " + std::to_string(list.size()) +
                                  " image(s), at least " +
                                  std::to_string(options.min_views_per_label) + " needed");
    const int index = static_cast<int>(lib.labels.size());
    lib.labels.push_back(label);
    for (const LabelledImage* im : list) {
      if (im->image.empty()) throw std::invalid_argument(im->source + ": empty image");
      if (im->image.type() == CV_8UC3) {
        bgr = im->image;
        alpha.release();
      } else if (im->image.type() == CV_8UC4) {
        cv::cvtColor(im->image, bgr, cv::COLOR_BGRA2BGR);
        cv::extractChannel(im->image, alpha, 3);
        if (cv::countNonZero(alpha) == 0)
          throw std::invalid_argument(im->source + ": alpha is zero everywhere (no object pixels)");
        if (!options.use_alpha) alpha.release();
      } else {
        throw std::invalid_argument(im->source + ": expected an 8-bit BGR or BGRA image, got type " +
                                    std::to_string(im->image.type()));
      }
      LibraryView view;
      view.label = index;
      view.source = im->source;
      view.size_px = EffectiveSizePx(bgr.cols, bgr.rows);
      ComputeSignature(bgr, alpha, cv::Rect(0, 0, bgr.cols, bgr.rows), options.signature, ws,
                       view.signature);
      lib.views.push_back(std::move(view));
    }
  }
  TrainThresholds(lib, options);
  if (const std::string e = lib.Check(); !e.empty())
    throw std::logic_error("BuildLibrary produced an inconsistent library: " + e);
  return lib;
}

std::vector<LabelledImage> ReadLabelledImages(const fs::path& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw std::runtime_error(dir.string() + ": not a folder");
  std::vector<fs::path> folders;
  for (const fs::directory_entry& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    if (e.is_directory() && !name.empty() && name[0] != '.') folders.push_back(e.path());
  }
  if (ec) throw std::runtime_error(dir.string() + ": cannot list: " + ec.message());
  if (folders.empty())
    throw std::runtime_error(dir.string() + ": no label folders (expected DIR/<label>/*.png)");
  std::sort(folders.begin(), folders.end());
  std::vector<LabelledImage> images;
  for (const fs::path& folder : folders) {
    std::vector<fs::path> files;
    for (const fs::directory_entry& e : fs::directory_iterator(folder, ec)) {
      std::string ext = e.path().extension().string();
      std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
      if (e.is_regular_file() && ext == ".png" && e.path().filename().string()[0] != '.')
        files.push_back(e.path());
    }
    if (files.empty()) throw std::runtime_error(folder.string() + ": no .png images");
    std::sort(files.begin(), files.end());
    for (const fs::path& file : files) {
      cv::Mat image = cv::imread(file.string(), cv::IMREAD_UNCHANGED);
      if (image.empty()) throw std::runtime_error(file.string() + ": cannot read the image");
      if (image.depth() != CV_8U)
        throw std::runtime_error(file.string() + ": expected 8 bits per channel");
      if (image.channels() == 1) cv::cvtColor(image, image, cv::COLOR_GRAY2BGR);
      else if (image.channels() == 2)
        throw std::runtime_error(file.string() + ": gray+alpha images are not supported");
      LabelledImage li;
      li.label = folder.filename().string();
      li.image = image;
      li.source = (folder.filename() / file.filename()).string();
      images.push_back(std::move(li));
    }
  }
  return images;
}

}  // namespace raven::recognition
