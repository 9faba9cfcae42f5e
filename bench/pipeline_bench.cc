// Timings of the whole RavenVision pipeline (src/raven/pipeline,
// RavenPipeline::Process: rectification when calibrated, contrast
// features, histogram zooming, feature group correspondence, range fusion,
// depth mapping) on simulated drives, on one core.
//
// Budget (README, features_bench.cc): 0.25 ms per 160x120 frame and 3 ms per
// 1280x720 frame for the whole pipeline.
//
// Rigs: each drive's nominal rig (the rated view angles, no corrections),
// and for the `raven` drive also the rig `raven demo` ranges it with, the
// cross-hair-calibrated one (thesis 4.5; polynomial alpha/beta models, whose
// triangulation costs more than the rated angles' closed form).
//
// Inputs: the `raven` drive (160x120, 60 frames, the thesis's conditions)
// and the `hd` drive (1280x720, 12 frames spread over the same approach:
// an HD frame takes about a second to ray-cast, so few are rendered),
// rendered once in memory and cached in statics, outside every timed loop.
// Frames are cycled in drive order; warm-up is one untimed pass over the
// drive, so that every buffer has reached its largest size before timing
// (the pipeline allocates once per resolution, STYLE "Hot loops").
//
// Baseline in the same binary: OpenCV's block matcher cv::StereoBM on the
// grayscale images of the same frames, with the disparity range the scene
// needs: numDisparities = ceil(f s / 2 m) rounded up to a multiple of 16
// (f = (W/2) / tan(hfov/2) from the rig, s the baseline, 2 m the nearest
// range the pipeline also searches), blockSize 9 at 160x120 and 15 at
// 1280x720. StereoBM gives a dense disparity map, not objects, so the ratio
// is of the work a stereo front end costs, not of equal outputs. OpenCV
// runs single-threaded (cv::setNumThreads(1)) for both. Each pipeline
// benchmark reports ratio_vs_stereobm = StereoBM median ms per frame /
// pipeline median ms per frame, both measured in this process on the same
// frames (> 1: the pipeline is faster).
//
// The allocation benchmarks count global operator new calls (all forms,
// replaced below) made inside Process() after warm-up. cv::Mat buffers are
// counted too: OpenCV's default allocator creates each buffer's UMatData
// header with new (checked at the start of the benchmark).
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <new>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

#include <unistd.h>

#include "bench_drive.h"
#include "raven/calibration/simulated_crosshair.h"
#include "raven/pipeline/raven_pipeline.h"
#include "raven/sim/scenario.h"
#include "raven/sim/simulate.h"

// ---- Counting operator new ------------------------------------------------
// Every replaceable allocation function, so that nothing slips past through
// an overload that was not replaced. Counting happens only while
// g_count_allocations is set (around Process() in the allocation benchmarks).
namespace {

std::atomic<bool> g_count_allocations{false};
std::atomic<int64_t> g_allocations{0};
std::atomic<int64_t> g_allocated_bytes{0};

void Count(std::size_t size) {
  if (g_count_allocations.load(std::memory_order_relaxed)) {
    g_allocations.fetch_add(1, std::memory_order_relaxed);
    g_allocated_bytes.fetch_add(static_cast<int64_t>(size), std::memory_order_relaxed);
  }
}

void* AllocateOrNull(std::size_t size) noexcept {
  Count(size);
  return std::malloc(size == 0 ? 1 : size);
}

void* AlignedAllocateOrNull(std::size_t size, std::align_val_t alignment) noexcept {
  Count(size);
  const std::size_t a = std::max(static_cast<std::size_t>(alignment), sizeof(void*));
  // aligned_alloc wants a size that is a multiple of the alignment.
  const std::size_t rounded = (std::max<std::size_t>(size, 1) + a - 1) / a * a;
  return std::aligned_alloc(a, rounded);
}

// Out of line: inlined into a caller, a plain free() of memory from the
// replaced operator new trips GCC's -Wmismatched-new-delete.
[[gnu::noinline]] void Release(void* p) noexcept { std::free(p); }

}  // namespace

void* operator new(std::size_t size) {
  if (void* p = AllocateOrNull(size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) {
  if (void* p = AllocateOrNull(size)) return p;
  throw std::bad_alloc();
}
void* operator new(std::size_t size, const std::nothrow_t&) noexcept { return AllocateOrNull(size); }
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept { return AllocateOrNull(size); }
void* operator new(std::size_t size, std::align_val_t alignment) {
  if (void* p = AlignedAllocateOrNull(size, alignment)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size, std::align_val_t alignment) {
  if (void* p = AlignedAllocateOrNull(size, alignment)) return p;
  throw std::bad_alloc();
}
void* operator new(std::size_t size, std::align_val_t alignment, const std::nothrow_t&) noexcept {
  return AlignedAllocateOrNull(size, alignment);
}
void* operator new[](std::size_t size, std::align_val_t alignment, const std::nothrow_t&) noexcept {
  return AlignedAllocateOrNull(size, alignment);
}
void operator delete(void* p) noexcept { Release(p); }
void operator delete[](void* p) noexcept { Release(p); }
void operator delete(void* p, std::size_t) noexcept { Release(p); }
void operator delete[](void* p, std::size_t) noexcept { Release(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { Release(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { Release(p); }
void operator delete(void* p, std::align_val_t) noexcept { Release(p); }
void operator delete[](void* p, std::align_val_t) noexcept { Release(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { Release(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { Release(p); }
void operator delete(void* p, std::align_val_t, const std::nothrow_t&) noexcept { Release(p); }
void operator delete[](void* p, std::align_val_t, const std::nothrow_t&) noexcept { Release(p); }

namespace {

using raven::bench::Clock;
using raven::bench::Drive;
using raven::bench::Median;
using raven::bench::MillisecondsBetween;

Drive RenderDrive(const std::string& scenario, int frames, int stereobm_block_size) {
  return raven::bench::RenderDrive(scenario, scenario, 0, 0, frames, stereobm_block_size);
}

constexpr int kRavenFrames = 60;  // the whole thesis-conditions drive
constexpr int kHdFrames = 12;     // ~1 s of ray casting each

const Drive& RavenDrive() {
  static const Drive drive = RenderDrive("raven", kRavenFrames, 9);
  return drive;
}
const Drive& HdDrive() {
  static const Drive drive = RenderDrive("hd", kHdFrames, 15);
  return drive;
}

// The `raven` rig calibrated as `raven demo` calibrates it
// (calibration/simulated_crosshair.h), in a temporary folder removed again.
const raven::Rig& CalibratedRavenRig() {
  static const raven::Rig rig = [] {
    namespace fs = std::filesystem;
    const fs::path dir = fs::temp_directory_path() / ("raven_bench_crosshair_" + std::to_string(::getpid()));
    const raven::Rig calibrated =
        raven::calibration::CalibrateSimulatedRig(raven::sim::ScenarioOptions("raven"), dir.string()).rig;
    std::error_code ec;
    fs::remove_all(dir, ec);
    return calibrated;
  }();
  return rig;
}

int StereoBmDisparities(const raven::Rig& rig) {
  return raven::bench::StereoBmDisparities(rig, raven::RavenPipelineOptions{}.min_range_m);
}

cv::Ptr<cv::StereoBM> MakeStereoBm(const Drive& d) {
  return cv::StereoBM::create(StereoBmDisparities(d.rig), d.stereobm_block_size);
}

// StereoBM's median milliseconds per frame on a drive, measured once per
// process: one warm-up pass, then whole passes until at least 0.5 s and two
// passes have been timed.
struct StereoBmTiming {
  int num_disparities = 0;
  double median_ms = 0;
};

StereoBmTiming MeasureStereoBm(const Drive& d) {
  cv::setNumThreads(1);
  cv::Ptr<cv::StereoBM> bm = MakeStereoBm(d);
  cv::Mat disparity;
  for (size_t i = 0; i < d.size(); ++i) bm->compute(d.left_gray[i], d.right_gray[i], disparity);
  std::vector<double> samples;
  double total_ms = 0;
  for (int pass = 0; pass < 2 || total_ms < 500.0; ++pass) {
    for (size_t i = 0; i < d.size(); ++i) {
      const Clock::time_point t0 = Clock::now();
      bm->compute(d.left_gray[i], d.right_gray[i], disparity);
      const double ms = MillisecondsBetween(t0, Clock::now());
      samples.push_back(ms);
      total_ms += ms;
    }
  }
  return {StereoBmDisparities(d.rig), Median(std::move(samples))};
}

// Cached per drive (by name: asking for one drive must not render the other).
const StereoBmTiming& StereoBmOn(const Drive& d) {
  if (d.name == "hd") {
    static const StereoBmTiming hd = MeasureStereoBm(d);
    return hd;
  }
  static const StereoBmTiming raven = MeasureStereoBm(d);
  return raven;
}

// One untimed pass over the drive; returns the detections per frame over
// it (exactly one visit per frame, unlike the timed loop, whose iteration
// count need not be a multiple of the drive's length).
double WarmUp(raven::RavenPipeline& pipeline, const Drive& d, raven::PipelineFrameResult& result) {
  size_t detections = 0;
  for (size_t i = 0; i < d.size(); ++i) {
    pipeline.Process(d.left[i], d.right[i], result);
    detections += result.detections.size();
  }
  return static_cast<double>(detections) / static_cast<double>(d.size());
}

// RavenPipeline::Process, frames cycled; median_ms is the median of the
// per-call times of this run (the reported time is Google Benchmark's mean).
void PipelineOnDrive(benchmark::State& state, const Drive& d, const raven::Rig& rig) {
  cv::setNumThreads(1);
  const StereoBmTiming& baseline = StereoBmOn(d);  // measured before the pipeline's timed loop
  raven::RavenPipeline pipeline(rig);
  raven::PipelineFrameResult result;
  const double detections_per_frame = WarmUp(pipeline, d, result);

  // Per-call times in a ring that is allocated before timing.
  std::vector<double> samples(size_t{1} << 16);
  size_t calls = 0, i = 0;
  for (auto _ : state) {
    const Clock::time_point t0 = Clock::now();
    pipeline.Process(d.left[i], d.right[i], result);
    samples[calls % samples.size()] = MillisecondsBetween(t0, Clock::now());
    ++calls;
    benchmark::DoNotOptimize(result.detections.data());
    i = (i + 1) % d.size();
  }
  samples.resize(std::min(calls, samples.size()));
  const double median_ms = Median(samples);
  state.counters["median_ms"] = median_ms;
  state.counters["stereobm_median_ms"] = baseline.median_ms;
  state.counters["stereobm_disparities"] = baseline.num_disparities;
  state.counters["ratio_vs_stereobm"] = median_ms > 0 ? baseline.median_ms / median_ms : 0.0;
  state.counters["detections_per_frame"] = detections_per_frame;
  state.counters["frames_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_Pipeline_Raven160x120(benchmark::State& state) { PipelineOnDrive(state, RavenDrive(), RavenDrive().rig); }
void BM_Pipeline_Raven160x120Calibrated(benchmark::State& state) {
  PipelineOnDrive(state, RavenDrive(), CalibratedRavenRig());
}
void BM_Pipeline_Hd1280x720(benchmark::State& state) { PipelineOnDrive(state, HdDrive(), HdDrive().rig); }
BENCHMARK(BM_Pipeline_Raven160x120)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Pipeline_Raven160x120Calibrated)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Pipeline_Hd1280x720)->Unit(benchmark::kMillisecond);

// The baseline on its own, timed by Google Benchmark on the same frames.
void StereoBmOnDrive(benchmark::State& state, const Drive& d) {
  cv::setNumThreads(1);
  cv::Ptr<cv::StereoBM> bm = MakeStereoBm(d);
  cv::Mat disparity;
  for (size_t i = 0; i < d.size(); ++i) bm->compute(d.left_gray[i], d.right_gray[i], disparity);
  size_t i = 0;
  for (auto _ : state) {
    bm->compute(d.left_gray[i], d.right_gray[i], disparity);
    benchmark::DoNotOptimize(disparity.data);
    i = (i + 1) % d.size();
  }
  state.counters["num_disparities"] = StereoBmDisparities(d.rig);
  state.counters["block_size"] = d.stereobm_block_size;
}

void BM_PipelineBaseline_StereoBM_Raven160x120(benchmark::State& state) { StereoBmOnDrive(state, RavenDrive()); }
void BM_PipelineBaseline_StereoBM_Hd1280x720(benchmark::State& state) { StereoBmOnDrive(state, HdDrive()); }
BENCHMARK(BM_PipelineBaseline_StereoBM_Raven160x120)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_PipelineBaseline_StereoBM_Hd1280x720)->Unit(benchmark::kMillisecond);

// Steady state allocates nothing: operator new calls inside Process() after
// the warm-up pass, over two whole passes of the drive (every frame twice).
void AllocationsOnDrive(benchmark::State& state, const Drive& d, const raven::Rig* rig = nullptr) {
  cv::setNumThreads(1);
  {
    // The counter must see what it claims to see, cv::Mat buffers included.
    g_allocations = 0;
    g_count_allocations = true;
    cv::Mat probe(8, 8, CV_8UC3);
    g_count_allocations = false;
    benchmark::DoNotOptimize(probe.data);
    if (g_allocations.load() == 0) {
      state.SkipWithError("the operator new counter does not see cv::Mat allocations");
      return;
    }
  }
  raven::RavenPipeline pipeline(rig != nullptr ? *rig : d.rig);
  raven::PipelineFrameResult result;
  // The warm-up pass is counted too: it is where the buffers grow, so a
  // non-zero figure there shows the counter sees the pipeline's allocations.
  g_allocations = 0;
  g_count_allocations = true;
  WarmUp(pipeline, d, result);
  g_count_allocations = false;
  const int64_t warmup_allocations = g_allocations.load();

  int64_t allocations = 0, bytes = 0, max_in_a_frame = 0, frames_allocating = 0;
  size_t i = 0;
  for (auto _ : state) {
    g_allocations = 0;
    g_allocated_bytes = 0;
    g_count_allocations = true;
    pipeline.Process(d.left[i], d.right[i], result);
    g_count_allocations = false;
    const int64_t n = g_allocations.load();
    allocations += n;
    bytes += g_allocated_bytes.load();
    max_in_a_frame = std::max(max_in_a_frame, n);
    frames_allocating += n > 0 ? 1 : 0;
    i = (i + 1) % d.size();
  }
  const double frames = static_cast<double>(std::max<int64_t>(1, state.iterations()));
  state.counters["allocs_per_frame"] = static_cast<double>(allocations) / frames;
  state.counters["bytes_per_frame"] = static_cast<double>(bytes) / frames;
  state.counters["max_allocs_in_a_frame"] = static_cast<double>(max_in_a_frame);
  state.counters["frames_allocating"] = static_cast<double>(frames_allocating);
  state.counters["warmup_pass_allocs"] = static_cast<double>(warmup_allocations);
}

void BM_PipelineAllocations_Raven160x120(benchmark::State& state) { AllocationsOnDrive(state, RavenDrive()); }
void BM_PipelineAllocations_Raven160x120Calibrated(benchmark::State& state) {
  AllocationsOnDrive(state, RavenDrive(), &CalibratedRavenRig());
}
void BM_PipelineAllocations_Hd1280x720(benchmark::State& state) { AllocationsOnDrive(state, HdDrive()); }
BENCHMARK(BM_PipelineAllocations_Raven160x120)->Unit(benchmark::kMicrosecond)->Iterations(2 * kRavenFrames);
BENCHMARK(BM_PipelineAllocations_Raven160x120Calibrated)
    ->Unit(benchmark::kMicrosecond)
    ->Iterations(2 * kRavenFrames);
BENCHMARK(BM_PipelineAllocations_Hd1280x720)->Unit(benchmark::kMillisecond)->Iterations(2 * kHdFrames);

}  // namespace
