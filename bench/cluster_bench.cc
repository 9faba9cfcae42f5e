// Timings of histogram zooming (src/raven/cluster, thesis 3.5) per frame,
// one core, warm workspace, at 160x120 (the thesis's frames) and 1280x720.
//
// Budget: the whole pipeline gets 0.25 ms per 160x120 frame and 3 ms per
// 1280x720 frame; clustering should be a small part of it.
//
// Inputs: sixteen pre-built synthetic feature sets per size and kind
// (tests/raven/cluster/synthetic_scene.h: rectangles, discs and triangles
// with texture, clutter patches, noise), cycled so that no single frame sits
// in the cache; `busy` frames carry many dense clutter patches (trees,
// buildings) - the worst case, where many bins pass the threshold and their
// zooms crawl. Warm-up: one untimed call per frame, so buffers are
// allocated before timing.
//
// Baselines in the same binary: the reference zoom (every count a loop over
// the points, the test oracle); OpenCV's cv::integral of the mask alone (the
// floor of the table-based method); and connected components of the feature
// mask dilated by the edge band (cv::dilate + cv::connectedComponentsWithStats,
// the usual off-the-shelf way to cluster a binary mask into boxes).
// BM_HistogramZoom reports `vs_integral` and `vs_connected_components`: its
// time per frame over the baseline's, measured in this process on the same
// frames. OpenCV runs single-threaded here.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <map>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <tuple>
#include <vector>

#include "../tests/raven/cluster/synthetic_scene.h"
#include "raven/cluster/histogram_zoom.h"
#include "raven/cluster/subpixel_edges.h"

namespace raven {
namespace {

using Clock = std::chrono::steady_clock;

constexpr int kFramesPerSet = 16;

struct FrameSet {
  cv::Size size;
  std::vector<testing::SyntheticScene> scenes;
  std::vector<cv::Mat> masks;  // the same features as CV_8UC1 masks (baselines)
  double mean_features = 0;
};

const FrameSet& Frames(int width, int height, bool busy) {
  // One core, as the budget is stated.
  static const bool single_threaded = (cv::setNumThreads(1), true);
  (void)single_threaded;
  static std::map<std::tuple<int, int, bool>, FrameSet> cache;
  FrameSet& set = cache[{width, height, busy}];
  if (!set.scenes.empty()) return set;
  set.size = cv::Size(width, height);
  testing::RandomSceneOptions o;
  if (busy) {
    o.max_targets = 8;
    o.max_clutter_patches = 8;
    o.min_clutter = 0.2;
    o.max_clutter = 0.4;
    o.max_noise = 0.04;
  }
  for (int i = 0; i < kFramesPerSet; ++i) {
    set.scenes.push_back(testing::MakeRandomScene(set.size, 100u + static_cast<uint32_t>(i), o));
    cv::Mat mask(set.size, CV_8UC1, cv::Scalar(0));
    for (const cv::Point& p : set.scenes.back().features.points) mask.at<uchar>(p) = 255;
    set.masks.push_back(mask);
    set.mean_features +=
        static_cast<double>(set.scenes.back().features.points.size()) / kFramesPerSet;
  }
  return set;
}

enum class Baseline { kIntegral, kConnectedComponents };

struct BaselineBuffers {
  cv::Mat sat, dilated, labels, stats, centroids;
};

// One baseline frame; returns the number of boxes found.
int RunBaseline(Baseline baseline, const FrameSet& set, int frame, BaselineBuffers& b) {
  if (baseline == Baseline::kIntegral) {
    cv::integral(set.masks[frame], b.sat, CV_32S);
    return 0;
  }
  // Dilating by the edge band joins a target's outline and texture into one
  // component, as the zoom's band does.
  const int band = HistogramZoomOptions::ForImageWidth(set.size.width).edge_band_px;
  const cv::Mat kernel =
      cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * band + 1, 2 * band + 1));
  cv::dilate(set.masks[frame], b.dilated, kernel);
  return cv::connectedComponentsWithStats(b.dilated, b.labels, b.stats, b.centroids, 8, CV_32S) - 1;
}

// Baseline nanoseconds per frame, measured once per frame set and cached.
double BaselineNsPerFrame(Baseline baseline, int width, int height, bool busy) {
  static std::map<std::tuple<int, int, int, bool>, double> cache;
  const auto key = std::make_tuple(static_cast<int>(baseline), width, height, busy);
  if (auto it = cache.find(key); it != cache.end()) return it->second;
  const FrameSet& set = Frames(width, height, busy);
  BaselineBuffers buffers;
  for (int i = 0; i < kFramesPerSet; ++i) RunBaseline(baseline, set, i, buffers);  // warm-up
  // At least two passes over the frames; the best of five rounds.
  const int reps = std::max(2 * kFramesPerSet, static_cast<int>(1e7 / set.size.area()));
  double best = 1e300;
  for (int round = 0; round < 5; ++round) {
    const auto start = Clock::now();
    for (int i = 0; i < reps; ++i)
      benchmark::DoNotOptimize(RunBaseline(baseline, set, i % kFramesPerSet, buffers));
    best = std::min(best,
                    std::chrono::duration<double, std::nano>(Clock::now() - start).count() / reps);
  }
  cache[key] = best;
  return best;
}

void BM_HistogramZoom(benchmark::State& state) {
  const int width = static_cast<int>(state.range(0)), height = static_cast<int>(state.range(1));
  const bool busy = state.range(2) != 0;
  const FrameSet& set = Frames(width, height, busy);
  const HistogramZoomOptions options = HistogramZoomOptions::ForImageWidth(width);
  HistogramZoomWorkspace workspace;
  HistogramZoomResult result;
  for (const auto& scene : set.scenes)  // warm-up: buffers reach their size
    HistogramZoom(scene.features, set.size, options, workspace, result);
  const double integral_ns = BaselineNsPerFrame(Baseline::kIntegral, width, height, busy);
  const double components_ns =
      BaselineNsPerFrame(Baseline::kConnectedComponents, width, height, busy);
  double elapsed_ns = 0, windows = 0, bins = 0, iterations = 0;
  int i = 0;
  for (auto _ : state) {
    const auto start = Clock::now();
    HistogramZoom(set.scenes[i].features, set.size, options, workspace, result);
    elapsed_ns += std::chrono::duration<double, std::nano>(Clock::now() - start).count();
    benchmark::DoNotOptimize(result.windows.data());
    windows += static_cast<double>(result.windows.size());
    bins += result.stats.bins_over_threshold;
    iterations += result.stats.iterations;
    i = (i + 1) % kFramesPerSet;
  }
  const double n = static_cast<double>(std::max<benchmark::IterationCount>(1, state.iterations()));
  state.counters["features"] = set.mean_features;
  state.counters["bins_selected"] = bins / n;
  state.counters["shrink_steps"] = iterations / n;
  state.counters["windows"] = windows / n;
  state.counters["us_per_frame"] = elapsed_ns / n / 1e3;
  state.counters["vs_integral"] = elapsed_ns / n / integral_ns;
  state.counters["vs_connected_components"] = elapsed_ns / n / components_ns;
}

void BM_HistogramZoomReference(benchmark::State& state) {
  const FrameSet& set = Frames(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)),
                               state.range(2) != 0);
  const HistogramZoomOptions options = HistogramZoomOptions::ForImageWidth(set.size.width);
  int i = 0;
  for (auto _ : state) {
    const HistogramZoomResult result =
        HistogramZoomReference(set.scenes[i].features, set.size, options);
    benchmark::DoNotOptimize(result.windows.data());
    i = (i + 1) % kFramesPerSet;
  }
  state.counters["features"] = set.mean_features;
}

void BM_ClusterBaseline(benchmark::State& state, Baseline baseline) {
  const FrameSet& set = Frames(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)),
                               state.range(2) != 0);
  BaselineBuffers buffers;
  for (int i = 0; i < kFramesPerSet; ++i) RunBaseline(baseline, set, i, buffers);  // warm-up
  double boxes = 0;
  int i = 0;
  for (auto _ : state) {
    boxes += RunBaseline(baseline, set, i, buffers);
    i = (i + 1) % kFramesPerSet;
  }
  const double n = static_cast<double>(std::max<benchmark::IterationCount>(1, state.iterations()));
  state.counters["features"] = set.mean_features;
  state.counters["boxes"] = boxes / n;
}

void ClusterSizes(benchmark::internal::Benchmark* b) {
  b->ArgNames({"w", "h", "busy"});
  for (const int busy : {0, 1}) b->Args({160, 120, busy})->Args({1280, 720, busy});
  b->Unit(benchmark::kMicrosecond);
}

// Sub-pixel edges of one fitted window (cluster/subpixel_edges.h), as the
// pipeline refines each detection it reports: an 8x6 px face (about the
// `raven` drive's typical target) and a 40x30 px one (a near vehicle at
// hd), on a background with 3 levels of sensor noise, the row above the
// face half covered.
void BM_SubpixelEdges(benchmark::State& state) {
  const int side = static_cast<int>(state.range(0));
  cv::Mat image(side + 20, side * 4 / 3 + 20, CV_8UC3);
  cv::randn(image, cv::Scalar(90, 140, 60), cv::Scalar(3, 3, 3));
  const cv::Rect face(10, 10, side * 4 / 3, side);
  image(face).setTo(cv::Scalar(40, 30, 200));
  image.row(face.y - 1).colRange(face.x, face.x + face.width).setTo(cv::Scalar(65, 85, 130));
  const SubpixelEdgeOptions options;
  for (auto _ : state) {
    const SubpixelEdges e = RefineWindowEdges(image, face, options);
    benchmark::DoNotOptimize(e.box);
  }
}
BENCHMARK(BM_SubpixelEdges)->ArgName("side")->Arg(6)->Arg(30)->Unit(benchmark::kNanosecond);

BENCHMARK(BM_HistogramZoom)->Apply(ClusterSizes);
BENCHMARK(BM_HistogramZoomReference)->Apply(ClusterSizes);
BENCHMARK_CAPTURE(BM_ClusterBaseline, opencv_integral, Baseline::kIntegral)->Apply(ClusterSizes);
BENCHMARK_CAPTURE(BM_ClusterBaseline, opencv_connected_components, Baseline::kConnectedComponents)
    ->Apply(ClusterSizes);

}  // namespace
}  // namespace raven
