// Timings of the simulator (src/raven/sim). The goal: a 60-frame
// 160x120 drive renders in under 10 s on one core. The renderer is
// single-threaded by design, so these are one-core figures.
//
// Baseline in the same binary: cv::imencode of the same frames as PNG (the
// encoding every `raven simulate` run also pays), with the ratio printed.
#include <chrono>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>
#include <opencv2/imgcodecs.hpp>

#include "raven/sim/scenario.h"
#include "raven/sim/simulate.h"

namespace {

using raven::sim::RenderedStereoFrame;
using raven::sim::ScenarioOptions;
using raven::sim::Simulator;

// The whole 60-frame raven drive at 160x120 in memory, including building
// the scene and precomputing the ray maps (what `raven simulate` does
// before writing PNGs).
void BM_RavenDrive60Frames(benchmark::State& state) {
  const auto options = ScenarioOptions("raven");
  RenderedStereoFrame frame;
  int64_t samples = 0, tests = 0;
  for (auto _ : state) {
    Simulator sim(options);
    for (int f = 0; f < sim.frame_count(); ++f) {
      sim.Render(f, &frame);
      samples += frame.stats.samples;
      tests += frame.stats.intersection_tests;
    }
    benchmark::DoNotOptimize(frame.right.data);
  }
  state.counters["frames"] = benchmark::Counter(60.0 * state.iterations(), benchmark::Counter::kIsRate);
  state.counters["tests_per_ray"] = static_cast<double>(tests) / std::max<int64_t>(1, samples);
}
BENCHMARK(BM_RavenDrive60Frames)->Unit(benchmark::kMillisecond)->MinTime(2.0);

// One frame of a scenario (the simulator built once, frames cycled).
void RenderFrames(benchmark::State& state, const std::string& scenario) {
  const auto options = ScenarioOptions(scenario);
  Simulator sim(options);
  RenderedStereoFrame frame;
  sim.Render(0, &frame);  // warm-up: buffers allocated
  int f = 0;
  for (auto _ : state) {
    sim.Render(f, &frame);
    f = (f + 7) % sim.frame_count();
    benchmark::DoNotOptimize(frame.right.data);
  }
  state.counters["rays"] = benchmark::Counter(static_cast<double>(frame.stats.samples),
                                              benchmark::Counter::kDefaults);
}
void BM_RenderFrame_Raven(benchmark::State& state) { RenderFrames(state, "raven"); }
void BM_RenderFrame_Ideal(benchmark::State& state) { RenderFrames(state, "ideal"); }
void BM_RenderFrame_Hd(benchmark::State& state) { RenderFrames(state, "hd"); }
void BM_RenderFrame_Crosshair(benchmark::State& state) { RenderFrames(state, "crosshair"); }
BENCHMARK(BM_RenderFrame_Raven)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RenderFrame_Ideal)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RenderFrame_Crosshair)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RenderFrame_Hd)->Unit(benchmark::kMillisecond)->Iterations(3);

// Baseline: OpenCV encoding the same raven stereo pairs as PNG in memory
// (what every `raven simulate` frame also pays), and the ratio of
// rendering to it, measured on the same frames.
void BM_Baseline_PngEncodePair_Raven(benchmark::State& state) {
  Simulator sim(ScenarioOptions("raven"));
  std::vector<RenderedStereoFrame> frames(6);
  double render_s = 0;
  for (size_t i = 0; i < frames.size(); ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    sim.Render(static_cast<int>(i) * 10, &frames[i]);
    render_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  std::vector<uchar> buffer;
  size_t i = 0;
  int64_t encoded = 0;
  double encode_s = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    cv::imencode(".png", frames[i].left, buffer);
    cv::imencode(".png", frames[i].right, buffer);
    encode_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    benchmark::DoNotOptimize(buffer.data());
    i = (i + 1) % frames.size();
    ++encoded;
  }
  state.counters["render_over_png"] =
      (render_s / frames.size()) / (encode_s / std::max<int64_t>(1, encoded));
}
BENCHMARK(BM_Baseline_PngEncodePair_Raven)->Unit(benchmark::kMillisecond);

}  // namespace
