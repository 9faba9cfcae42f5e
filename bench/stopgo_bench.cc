// Timings of the Stop&Go baseline (src/raven/stopgo, StopGoPipeline::Process:
// classification of both images, the feature tables of Figure A.2,
// correspondence A.3, triangulation and validation A.4, clustering A.5) per
// resolution, against the RavenVision pipeline and OpenCV's StereoBM on the
// same frames, in this binary and this process, on one core.
//
// Drives (rendered once in memory, cached in statics, outside every timed
// loop; frames cycled in drive order; warm-up is one untimed pass, so that
// every buffer has reached its largest size before timing):
//   160x120   the `raven` drive, 60 frames (pipeline_bench.cc's frames)
//   640x480   the `ideal` drive at 640x480, 12 frames over the same approach
//             (the goal scenario; ~1 s of ray casting a frame)
//   1280x720  the `hd` drive, 12 frames (pipeline_bench.cc's frames)
// pipeline_bench.cc renders its drives in its own statics: running both
// files' benchmarks renders the shared drives twice (filter to avoid it).
//
// Baselines, measured in the same process on the same frames: the
// RavenVision pipeline with its defaults (RavenPipeline) and cv::StereoBM on
// the grayscale images with numDisparities = ceil(f s / 2 m) rounded up to a
// multiple of 16 (2 m: the nearest range both pipelines search) and
// blockSize 9 (15 at 1280x720), as pipeline_bench.cc does. StereoBM gives a
// dense disparity map, not objects: the ratio is of the work a stereo front
// end costs, not of equal outputs. OpenCV runs single-threaded. Counters:
// median_ms (this benchmark's per-call median), raven_median_ms,
// stereobm_median_ms, ratio_vs_raven = raven / stopgo and
// ratio_vs_stereobm = stereobm / stopgo (> 1: Stop&Go is faster), the mean
// per stage, detections per frame.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

#include "bench_drive.h"
#include "raven/pipeline/raven_pipeline.h"
#include "raven/sim/scenario.h"
#include "raven/sim/simulate.h"
#include "raven/stopgo/stopgo_pipeline.h"

namespace {

using raven::bench::Clock;
using raven::bench::Drive;
using raven::bench::Median;
using raven::bench::MillisecondsBetween;
using raven::bench::RenderDrive;

constexpr int kRavenFrames = 60;  // as pipeline_bench.cc
constexpr int kIdealFrames = 12;
constexpr int kHdFrames = 12;     // as pipeline_bench.cc

const Drive& Drive160() {
  static const Drive d = RenderDrive("raven 160x120", "raven", 0, 0, kRavenFrames, 9);
  return d;
}
const Drive& Drive640() {
  static const Drive d = RenderDrive("ideal 640x480", "ideal", 640, 480, kIdealFrames, 9);
  return d;
}
const Drive& Drive1280() {
  static const Drive d = RenderDrive("hd 1280x720", "hd", 0, 0, kHdFrames, 15);
  return d;
}

int StereoBmDisparities(const raven::Rig& rig) {
  return raven::bench::StereoBmDisparities(rig, raven::stopgo::StopGoPipelineOptions{}.min_range_m);
}

// Median ms per frame of a per-frame function: one warm-up pass, then whole
// passes until at least 0.5 s and two passes have been timed.
template <typename Fn>
double MedianPerFrame(const Drive& d, Fn&& fn) {
  for (size_t i = 0; i < d.size(); ++i) fn(i);
  std::vector<double> samples;
  double total_ms = 0;
  for (int pass = 0; pass < 2 || total_ms < 500.0; ++pass) {
    for (size_t i = 0; i < d.size(); ++i) {
      const Clock::time_point t0 = Clock::now();
      fn(i);
      const double ms = MillisecondsBetween(t0, Clock::now());
      samples.push_back(ms);
      total_ms += ms;
    }
  }
  return Median(std::move(samples));
}

struct Baselines {
  double stereobm_ms = 0, raven_ms = 0;
  int stereobm_disparities = 0;
};

Baselines MeasureBaselines(const Drive& d) {
  cv::setNumThreads(1);
  Baselines b;
  b.stereobm_disparities = StereoBmDisparities(d.rig);
  cv::Ptr<cv::StereoBM> bm = cv::StereoBM::create(b.stereobm_disparities, d.stereobm_block_size);
  cv::Mat disparity;
  b.stereobm_ms = MedianPerFrame(d, [&](size_t i) { bm->compute(d.left_gray[i], d.right_gray[i], disparity); });
  raven::RavenPipeline raven(d.rig);
  raven::PipelineFrameResult result;
  b.raven_ms = MedianPerFrame(d, [&](size_t i) { raven.Process(d.left[i], d.right[i], result); });
  return b;
}

// Cached per drive: measured once, before the first Stop&Go timed loop.
// (By name: asking for one drive must not render the others.)
const Baselines& BaselinesOn(const Drive& d) {
  if (d.name == "raven 160x120") {
    static const Baselines b = MeasureBaselines(d);
    return b;
  }
  if (d.name == "ideal 640x480") {
    static const Baselines b = MeasureBaselines(d);
    return b;
  }
  static const Baselines b = MeasureBaselines(d);
  return b;
}

void StopGoOnDrive(benchmark::State& state, const Drive& d) {
  cv::setNumThreads(1);
  const Baselines& baseline = BaselinesOn(d);
  raven::stopgo::StopGoPipeline pipeline(d.rig);
  raven::PipelineFrameResult result;
  size_t detections = 0;
  for (size_t i = 0; i < d.size(); ++i) {  // warm-up pass, one visit per frame
    pipeline.Process(d.left[i], d.right[i], result);
    detections += result.detections.size();
  }
  std::vector<double> samples(size_t{1} << 16);  // allocated before timing
  raven::StageTimings sum;
  size_t calls = 0, i = 0;
  for (auto _ : state) {
    const Clock::time_point t0 = Clock::now();
    pipeline.Process(d.left[i], d.right[i], result);
    samples[calls % samples.size()] = MillisecondsBetween(t0, Clock::now());
    sum.features_ms += result.timings.features_ms;
    sum.correspondence_ms += result.timings.correspondence_ms;
    sum.depth_ms += result.timings.depth_ms;
    sum.zoom_ms += result.timings.zoom_ms;
    ++calls;
    benchmark::DoNotOptimize(result.detections.data());
    i = (i + 1) % d.size();
  }
  samples.resize(std::min(calls, samples.size()));
  const double median_ms = Median(samples);
  const double n = static_cast<double>(std::max<size_t>(1, calls));
  state.SetLabel(d.name);
  state.counters["median_ms"] = median_ms;
  state.counters["raven_median_ms"] = baseline.raven_ms;
  state.counters["stereobm_median_ms"] = baseline.stereobm_ms;
  state.counters["stereobm_disparities"] = baseline.stereobm_disparities;
  state.counters["ratio_vs_raven"] = median_ms > 0 ? baseline.raven_ms / median_ms : 0.0;
  state.counters["ratio_vs_stereobm"] = median_ms > 0 ? baseline.stereobm_ms / median_ms : 0.0;
  state.counters["features_ms"] = sum.features_ms / n;        // A.2, both images + tables
  state.counters["correspondence_ms"] = sum.correspondence_ms / n;  // A.3
  state.counters["validation_ms"] = sum.depth_ms / n;         // triangulation + A.4
  state.counters["clustering_ms"] = sum.zoom_ms / n;          // A.5 + detections
  state.counters["detections_per_frame"] = static_cast<double>(detections) / static_cast<double>(d.size());
  state.counters["frames_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_StopGo_Raven160x120(benchmark::State& state) { StopGoOnDrive(state, Drive160()); }
void BM_StopGo_Ideal640x480(benchmark::State& state) { StopGoOnDrive(state, Drive640()); }
void BM_StopGo_Hd1280x720(benchmark::State& state) { StopGoOnDrive(state, Drive1280()); }
BENCHMARK(BM_StopGo_Raven160x120)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_StopGo_Ideal640x480)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_StopGo_Hd1280x720)->Unit(benchmark::kMillisecond);

// The baselines at 640x480 timed by Google Benchmark too (pipeline_bench.cc
// has them for 160x120 and 1280x720).
void BM_StopGoBaseline_RavenPipeline_Ideal640x480(benchmark::State& state) {
  cv::setNumThreads(1);
  const Drive& d = Drive640();
  raven::RavenPipeline pipeline(d.rig);
  raven::PipelineFrameResult result;
  for (size_t i = 0; i < d.size(); ++i) pipeline.Process(d.left[i], d.right[i], result);
  size_t i = 0;
  for (auto _ : state) {
    pipeline.Process(d.left[i], d.right[i], result);
    benchmark::DoNotOptimize(result.detections.data());
    i = (i + 1) % d.size();
  }
}
void BM_StopGoBaseline_StereoBM_Ideal640x480(benchmark::State& state) {
  cv::setNumThreads(1);
  const Drive& d = Drive640();
  cv::Ptr<cv::StereoBM> bm = cv::StereoBM::create(StereoBmDisparities(d.rig), d.stereobm_block_size);
  cv::Mat disparity;
  for (size_t i = 0; i < d.size(); ++i) bm->compute(d.left_gray[i], d.right_gray[i], disparity);
  size_t i = 0;
  for (auto _ : state) {
    bm->compute(d.left_gray[i], d.right_gray[i], disparity);
    benchmark::DoNotOptimize(disparity.data);
    i = (i + 1) % d.size();
  }
  state.counters["num_disparities"] = StereoBmDisparities(d.rig);
}
BENCHMARK(BM_StopGoBaseline_RavenPipeline_Ideal640x480)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_StopGoBaseline_StereoBM_Ideal640x480)->Unit(benchmark::kMillisecond);

}  // namespace
