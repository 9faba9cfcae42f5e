// Timings of registration preprocessing (src/raven/preprocess, thesis 3.4):
// one estimate of the vertical shift and roll per stereo pair, on one core.
//
// Goal (issue 4): <= 0.05 ms per 160x120 pair (the thesis: 20 ms).
//
// Inputs: `raven` scenario pairs (true optics, gains, noise) with the left
// sensor misaligned, pre-rendered and cycled. Warm-up: one untimed call per
// pair so that the workspace is allocated.
//
// Variants: the thesis's method alone (three whole strips, whole-pixel
// shifts, no refinement), the bands with de-rolling and subpixel shifts, the
// default (bands + point refinement), and tracking (TrackRegistration, what
// the Registrar runs on a video once it has a good estimate: the points
// alone from the last correction, here each pair's own full estimate). Baseline in the same binary:
// OpenCV's cv::findTransformECC with MOTION_EUCLIDEAN on the green
// channels, the standard tool for estimating a rotation + translation
// between two images; every variant reports `vs_ecc`, its time over ECC's,
// measured in this process.
#include <chrono>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <benchmark/benchmark.h>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include "raven/preprocess/registration.h"
#include "raven/sim/scenario.h"
#include "raven/sim/simulate.h"

namespace {

struct Pair {
  cv::Mat left, right;
};

const std::vector<Pair>& Pairs(int width, int height) {
  static std::map<std::pair<int, int>, std::vector<Pair>> cache;
  auto& pairs = cache[{width, height}];
  if (pairs.empty()) {
    const double shifts[] = {-6.5, 3.2, 8.0, -1.1};
    const double rolls[] = {1.5, -2.4, 0.6, 2.9};
    const int count = width > 640 ? 2 : 4;
    for (int i = 0; i < count; ++i) {
      raven::sim::SimulationOptions o = raven::sim::ScenarioOptions("raven");
      o.width = width;
      o.height = height;
      o.aa = 1;
      o.left_misalignment.shift_px = shifts[i];
      o.left_misalignment.roll_deg = rolls[i];
      auto frame = raven::sim::RenderStereoFrame(o, 10 + 13 * i);
      pairs.push_back({frame.left, frame.right});
    }
  }
  return pairs;
}

std::map<std::string, double>& EccSeconds() {
  static std::map<std::string, double> s;
  return s;
}

std::string SizeKey(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

void BM_EccBaseline(benchmark::State& state) {
  const int w = static_cast<int>(state.range(0)), h = static_cast<int>(state.range(1));
  const auto& pairs = Pairs(w, h);
  std::vector<std::pair<cv::Mat, cv::Mat>> green;
  for (const auto& p : pairs) {
    cv::Mat l, r;
    cv::extractChannel(p.left, l, 1);
    cv::extractChannel(p.right, r, 1);
    green.emplace_back(l, r);
  }
  cv::setNumThreads(1);
  const cv::TermCriteria stop(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 50, 1e-5);
  size_t i = 0;
  double total = 0;
  int64_t n = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    cv::Mat warp = cv::Mat::eye(2, 3, CV_32F);
    double cc = 0;
    try {
      cc = cv::findTransformECC(green[i].second, green[i].first, warp, cv::MOTION_EUCLIDEAN, stop,
                                cv::noArray(), 5);
    } catch (const cv::Exception&) {
      cc = -1;  // did not converge: timed anyway
    }
    benchmark::DoNotOptimize(cc);
    total += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ++n;
    i = (i + 1) % green.size();
  }
  EccSeconds()[SizeKey(w, h)] = total / static_cast<double>(n);
}

enum Variant { kThesis, kBands, kDefault, kTracking };

void BM_Registration(benchmark::State& state) {
  const int w = static_cast<int>(state.range(0)), h = static_cast<int>(state.range(1));
  const auto variant = static_cast<Variant>(state.range(2));
  raven::RegistrationOptions o;
  if (variant == kThesis) {
    o.sub_strips = 1;
    o.taper = false;
    o.refine_passes = 0;
    o.subpixel = raven::SubpixelFit::kNone;
    o.least_squares_subpixel = false;
  }
  if (variant != kDefault) o.point_refinement = false;
  const auto& pairs = Pairs(w, h);
  raven::RegistrationWorkspace ws;
  std::vector<raven::RegistrationEstimate> priors;
  for (const auto& p : pairs)  // warm-up, and the tracking's priors
    priors.push_back(raven::EstimateRegistration(p.left, p.right, o, ws));
  raven::RegistrationEstimate e;
  size_t i = 0;
  double total = 0;
  int64_t n = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    if (variant == kTracking)
      raven::TrackRegistration(pairs[i].left, pairs[i].right, priors[i].shift_px, priors[i].roll_deg, o,
                               ws, e);
    else
      raven::EstimateRegistration(pairs[i].left, pairs[i].right, o, ws, e);
    benchmark::DoNotOptimize(e.shift_px);
    total += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ++n;
    i = (i + 1) % pairs.size();
  }
  const double per = total / static_cast<double>(n);
  state.counters["us_per_pair"] = per * 1e6;
  const auto ecc = EccSeconds().find(SizeKey(w, h));
  if (ecc != EccSeconds().end()) state.counters["vs_ecc"] = per / ecc->second;
}

void Sizes(benchmark::internal::Benchmark* b, bool variants) {
  for (auto [w, h] : {std::pair{160, 120}, std::pair{640, 480}, std::pair{1280, 720}}) {
    if (variants)
      for (int v : {kThesis, kBands, kDefault, kTracking}) b->Args({w, h, v});
    else
      b->Args({w, h});
  }
}

// The left image warped by a correction (what raven run does every frame
// with --registration-apply warp): the vector path against the scalar loop
// in the same process.
void BM_WarpLeftToAligned(benchmark::State& state) {
  const int w = static_cast<int>(state.range(0)), h = static_cast<int>(state.range(1));
  const bool avx2 = state.range(2) != 0;
  const auto& pairs = Pairs(w, h);
  const cv::Matx23d m = raven::LeftFromAligned(-2.3, 1.1, pairs[0].left.size());
  cv::Mat out;
  raven::WarpLeftToAligned(pairs[0].left, m, out, avx2);  // allocates once
  for (auto _ : state) {
    raven::WarpLeftToAligned(pairs[0].left, m, out, avx2);
    benchmark::DoNotOptimize(out.data);
  }
  state.SetLabel(avx2 ? "avx2 (when the CPU has it)" : "scalar");
}

BENCHMARK(BM_WarpLeftToAligned)
    ->Args({160, 120, 1})
    ->Args({160, 120, 0})
    ->Args({1280, 720, 1})
    ->Args({1280, 720, 0})
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_EccBaseline)->Apply([](auto* b) { Sizes(b, false); })->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Registration)->Apply([](auto* b) { Sizes(b, true); })->Unit(benchmark::kMicrosecond);

}  // namespace
