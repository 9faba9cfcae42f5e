// Timings of contrast point feature extraction (src/raven/features), the
// four schemes of the thesis's Figure 4.2, at 160x120 (the thesis's
// frames), 640x480 and 1280x720, on one core.
//
// Budget: the whole pipeline gets 0.25 ms per 160x120 frame and 3 ms per
// 1280x720 frame; feature extraction should stay a small part of it - the
// aim for scheme (d), the pipeline's default, is < 30 us and < 1.5 ms.
//
// Inputs: four pre-built road-like images per size (a blurred random
// background, a gray road, per-pixel foliage, poles and colour signs,
// sensor noise), cycled so that no single image sits in the cache. Warm-up:
// one untimed call per image, so buffers are allocated before timing.
//
// Baseline in the same binary: OpenCV's cv::Canny (thresholds 50 / 150,
// 3x3 aperture) and one cv::Sobel x-derivative (CV_16S) on the gray image of
// the same frames, gray conversion included as it is for the schemes. Every
// scheme reports `vs_canny` and `vs_sobel`: its time per frame over the
// baseline's, measured in this process. OpenCV runs single-threaded here.
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <map>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include <benchmark/benchmark.h>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "raven/features/contrast_features.h"
#include "raven/core/supplementary_gray.h"

namespace {

using raven::ContrastOptions;
using raven::ContrastScheme;
using Clock = std::chrono::steady_clock;

// A road-like test image (like tests/raven/features/feature_test_images.h).
cv::Mat RoadLikeImage(cv::Size size, uint64_t seed) {
  cv::RNG rng(seed);
  cv::Mat texture(size, CV_32FC3);
  rng.fill(texture, cv::RNG::UNIFORM, 0.0, 1.0);
  const double scale = std::max(1.0, size.width / 160.0);
  cv::GaussianBlur(texture, texture, cv::Size(0, 0), 2.5 * scale);
  cv::Mat image;
  texture.convertTo(image, CV_8UC3, 400.0, -80.0);
  const int w = size.width, h = size.height;
  cv::rectangle(image, cv::Rect(0, 2 * h / 3, w, h - 2 * h / 3), cv::Scalar(95, 96, 98), cv::FILLED);
  for (int t = 0; t < 3; ++t) {
    const cv::Rect tree(w * (1 + 3 * t) / 10, h / 6, w / 8, h / 3);
    for (int y = tree.y; y < tree.y + tree.height; ++y)
      for (int x = tree.x; x < tree.x + tree.width; ++x) {
        const int v = rng.uniform(30, 100);
        image.at<cv::Vec3b>(y, x) = cv::Vec3b(static_cast<uint8_t>(v / 3), static_cast<uint8_t>(v),
                                              static_cast<uint8_t>(v / 2));
      }
  }
  for (int k = 0; k < 3; ++k) {
    const int x = w * (2 + 3 * k) / 10 + static_cast<int>(4 * scale);
    cv::rectangle(image, cv::Rect(x, h / 3, std::max(1, static_cast<int>(2 * scale)), h / 2),
                  cv::Scalar(60, 70, 80), cv::FILLED);
    cv::rectangle(image,
                  cv::Rect(x - static_cast<int>(5 * scale), h / 4, static_cast<int>(12 * scale),
                           static_cast<int>(10 * scale)),
                  k == 0 ? cv::Scalar(40, 40, 200) : k == 1 ? cv::Scalar(30, 200, 220) : cv::Scalar(230, 230, 230),
                  cv::FILLED);
  }
  cv::Mat noise(size, CV_16SC3), noisy;
  rng.fill(noise, cv::RNG::NORMAL, 0.0, 3.0);
  cv::add(image, noise, noisy, cv::noArray(), CV_8UC3);
  return noisy;
}

constexpr int kFramesPerSize = 4;

const std::vector<cv::Mat>& Frames(cv::Size size) {
  // One core, as the budget is stated: OpenCV would otherwise run Canny and
  // Sobel on its thread pool.
  static const bool single_threaded = (cv::setNumThreads(1), true);
  (void)single_threaded;
  static std::map<std::pair<int, int>, std::vector<cv::Mat>> cache;
  auto& frames = cache[{size.width, size.height}];
  if (frames.empty())
    for (int i = 0; i < kFramesPerSize; ++i) frames.push_back(RoadLikeImage(size, 100u + static_cast<uint64_t>(i)));
  return frames;
}

enum class Baseline { kCanny, kSobel };

// One baseline frame: supplementary gray, then Canny or Sobel.
void RunBaseline(Baseline baseline, const cv::Mat& bgr, cv::Mat& gray, cv::Mat& out) {
  raven::SupplementaryGray(bgr, gray);
  if (baseline == Baseline::kCanny)
    cv::Canny(gray, out, 50.0, 150.0, 3);
  else
    cv::Sobel(gray, out, CV_16S, 1, 0, 3);
}

// Baseline nanoseconds per frame, measured once per size and cached, for
// the ratio counters of the scheme benchmarks.
double BaselineNsPerFrame(Baseline baseline, cv::Size size) {
  static std::map<std::tuple<int, int, int>, double> cache;
  const auto key = std::make_tuple(static_cast<int>(baseline), size.width, size.height);
  if (auto it = cache.find(key); it != cache.end()) return it->second;
  const std::vector<cv::Mat>& frames = Frames(size);
  cv::Mat gray, out;
  for (const cv::Mat& f : frames) RunBaseline(baseline, f, gray, out);  // warm-up
  // About 0.2 s of repetitions, the best of five rounds.
  const int reps = std::max(8, static_cast<int>(2e7 / static_cast<double>(size.area())));
  double best = 1e300;
  for (int round = 0; round < 5; ++round) {
    const auto start = Clock::now();
    for (int i = 0; i < reps; ++i) RunBaseline(baseline, frames[i % kFramesPerSize], gray, out);
    const double ns = std::chrono::duration<double, std::nano>(Clock::now() - start).count() / reps;
    best = std::min(best, ns);
  }
  cache[key] = best;
  return best;
}

void BM_Contrast(benchmark::State& state, ContrastScheme scheme) {
  const cv::Size size(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  const std::vector<cv::Mat>& frames = Frames(size);
  ContrastOptions options;
  options.scheme = scheme;
  raven::FeatureSet out;
  raven::ContrastWorkspace workspace;
  for (const cv::Mat& f : frames) raven::ExtractContrastFeatures(f, options, out, workspace);  // warm-up
  const double canny_ns = BaselineNsPerFrame(Baseline::kCanny, size);
  const double sobel_ns = BaselineNsPerFrame(Baseline::kSobel, size);
  int64_t features = 0;
  double elapsed_ns = 0;
  int i = 0;
  for (auto _ : state) {
    const auto start = Clock::now();
    const raven::ContrastResult r = raven::ExtractContrastFeatures(frames[i], options, out, workspace);
    elapsed_ns += std::chrono::duration<double, std::nano>(Clock::now() - start).count();
    features += r.feature_count;
    benchmark::DoNotOptimize(out.points.data());
    i = (i + 1) % kFramesPerSize;
  }
  const double n = static_cast<double>(std::max<int64_t>(1, state.iterations()));
  state.counters["features"] = static_cast<double>(features) / n;
  state.counters["us_per_frame"] = elapsed_ns / n / 1e3;
  state.counters["vs_canny"] = elapsed_ns / n / canny_ns;
  state.counters["vs_sobel"] = elapsed_ns / n / sobel_ns;
  state.counters["Mpix_per_s"] = benchmark::Counter(static_cast<double>(size.area()) * n / 1e6,
                                                    benchmark::Counter::kIsRate);
}

void BM_Baseline(benchmark::State& state, Baseline baseline) {
  const cv::Size size(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  const std::vector<cv::Mat>& frames = Frames(size);
  cv::Mat gray, out;
  for (const cv::Mat& f : frames) RunBaseline(baseline, f, gray, out);
  int i = 0;
  for (auto _ : state) {
    RunBaseline(baseline, frames[i], gray, out);
    benchmark::DoNotOptimize(out.data);
    i = (i + 1) % kFramesPerSize;
  }
  state.counters["Mpix_per_s"] = benchmark::Counter(
      static_cast<double>(size.area()) * static_cast<double>(state.iterations()) / 1e6,
      benchmark::Counter::kIsRate);
}

void Sizes(benchmark::internal::Benchmark* b) {
  b->Args({160, 120})->Args({640, 480})->Args({1280, 720})->Unit(benchmark::kMicrosecond);
}

BENCHMARK_CAPTURE(BM_Contrast, a_full, ContrastScheme::kFullContrast)->Apply(Sizes);
BENCHMARK_CAPTURE(BM_Contrast, b_colour, ContrastScheme::kColourContrast)->Apply(Sizes);
BENCHMARK_CAPTURE(BM_Contrast, c_half, ContrastScheme::kHalfContrast)->Apply(Sizes);
BENCHMARK_CAPTURE(BM_Contrast, d_blurred_half, ContrastScheme::kBlurredHalfContrast)->Apply(Sizes);
BENCHMARK_CAPTURE(BM_Baseline, opencv_canny, Baseline::kCanny)->Apply(Sizes);
BENCHMARK_CAPTURE(BM_Baseline, opencv_sobel_dx, Baseline::kSobel)->Apply(Sizes);

}  // namespace
