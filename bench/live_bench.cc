// Throughput of the live runtime (raven run --show): the single-thread loop
// (read -> process -> write -> display, in turn) against the pipelined one
// (capture, processing and output/display on three threads with bounded
// queues; RunOptions::pipelined), the thesis's dual-processing
// recommendation (3.3). Goal (issue 8): >= 1.6x on two cores at 640x480,
// display included.
//
// Input: the `raven` drive simulated at 640x480 (kFrames frames), written once as
// a sequence folder in a temporary directory outside the timed loop, so that
// capture is what it is in `raven --sequence`: PNG decoding of both images
// plus the supplementary grayscale images. Each iteration replays the whole
// folder through RunPipeline with the RavenVision pipeline, a detections
// file (flushed per line, as the CLI writes it) and the display stage: the
// HUD drawn by live::LiveDisplay in headless mode (all the drawing of the
// window, without handing the image to the X server, which the benchmark
// machine may not have). Warm-up: one untimed run of each.
//
// Counters: fps, the steady-state throughput: frames per second between the
// output (line written and HUD drawn) of frame kSteadyTrim and that of frame
// N - 1 - kSteadyTrim, from per-frame timestamps taken when the display
// stage finishes, so that thread start, pipeline fill and drain and the
// opening and closing of files are left out; wall_fps, frames over the
// whole RunPipeline call (all of those included); latency_ms (CONTRACT
// latency: pair in memory -> objects known, queue wait included),
// end_to_end_ms (pair in memory -> displayed), both means over all frames;
// and in BM_LiveSpeedup the ratio pipelined fps / single-thread fps
// measured back to back in the same process (speedup: steady state;
// wall_speedup: whole runs).
#include <algorithm>
#include <chrono>
#include <filesystem>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "raven/io/rig_file.h"
#include "raven/live/live_display.h"
#include "raven/pipeline/raven_pipeline.h"
#include "raven/pipeline/runner.h"
#include "raven/sim/scenario.h"
#include "raven/sim/simulate.h"
#include "raven/source/stereo_source.h"

namespace {

namespace fs = std::filesystem;

// 60 frames, the length of the drive `raven demo` runs: with kSteadyTrim
// frames left out at each end, 55 frame intervals are timed per run, so
// one frame twice as slow as the others moves fps by under 2 %.
constexpr int kFrames = 60;
// Frames left out at each end of the steady-state window: the pipelined
// runtime needs two frames to fill its three stages and two to drain them.
constexpr int kSteadyTrim = 2;

struct LiveInput {
  fs::path dir;
  raven::Rig rig;
  ~LiveInput() {
    std::error_code ignored;
    fs::remove_all(dir, ignored);
  }
};

const LiveInput& Input() {
  static const std::unique_ptr<LiveInput> input = [] {
    auto in = std::make_unique<LiveInput>();
    in->dir = fs::temp_directory_path() / ("raven-live-bench-" + std::to_string(std::random_device{}()));
    raven::sim::SimulationOptions options = raven::sim::ScenarioOptions("raven");
    options.width = 640;
    options.height = 480;
    options.frames = kFrames;
    options.aa = 1;  // rendering speed only; the pipeline sees ordinary images
    raven::sim::Simulate(options, in->dir.string());
    in->rig = raven::ReadRigFile((in->dir / "rig.yml").string());
    return in;
  }();
  return *input;
}

struct RunFigures {
  double fps = 0;       // steady state (see the top of the file)
  double wall_fps = 0;  // whole run
  double latency_ms = 0, end_to_end_ms = 0;
  double process_ms = 0, output_ms = 0;  // per frame: pipeline, and line + display
  int64_t frames = 0;
};

// Capture alone: Read() over the folder (PNG decoding, grayscale), ms per pair.
double CaptureMs() {
  const LiveInput& in = Input();
  raven::SourceOptions source_options;
  source_options.expected_size = cv::Size(in.rig.image_width, in.rig.image_height);
  auto source = raven::OpenSequenceFolder(in.dir.string(), source_options);
  raven::StereoFrame frame;
  int n = 0;
  const auto start = std::chrono::steady_clock::now();
  while (source->Read(frame).status != raven::ReadStatus::kEnd) ++n;
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count() /
         std::max(1, n);
}

RunFigures RunOnce(bool pipelined) {
  const LiveInput& in = Input();
  raven::SourceOptions source_options;
  source_options.expected_size = cv::Size(in.rig.image_width, in.rig.image_height);
  auto source = raven::OpenSequenceFolder(in.dir.string(), source_options);
  raven::RavenPipeline pipeline(in.rig);
  raven::live::LiveDisplayOptions display_options;
  display_options.headless = true;
  display_options.hud.map.hfov_deg = in.rig.hfov_deg;
  raven::live::LiveDisplay display(display_options);
  raven::RunOptions run;
  run.pipelined = pipelined;
  run.detections_path = (in.dir / (pipelined ? "p.jsonl" : "s.jsonl")).string();
  double display_ms = 0;
  std::vector<std::chrono::steady_clock::time_point> output_done;  // per frame
  output_done.reserve(kFrames);
  raven::RunObserver observer = [&](const raven::RunFrameView& v) {
    const auto start = std::chrono::steady_clock::now();
    raven::live::DisplayInput d;
    d.left = &v.frame.left;
    d.right = &v.frame.right;
    d.matched_right = &v.matched_right;
    d.objects = &v.result.detections;
    d.status.frame = v.frame.index;
    d.status.latency_ms = v.latency_ms;
    d.status.timings = v.result.timings;
    const bool go_on = display.Show(d);
    const auto done = std::chrono::steady_clock::now();
    display_ms += std::chrono::duration<double, std::milli>(done - start).count();
    output_done.push_back(done);
    return go_on;
  };
  const raven::RunSummary s = raven::RunPipeline(*source, pipeline, run, {}, {}, observer);
  const double n = static_cast<double>(std::max<int64_t>(1, s.frames_processed));
  RunFigures f;
  f.wall_fps = s.fps;
  f.latency_ms = s.latency_ms_mean;
  f.end_to_end_ms = s.end_to_end_ms_mean;
  f.process_ms = s.stage_ms_mean.total_ms;
  f.output_ms = display_ms / n;
  f.frames = s.frames_processed;
  const size_t first = kSteadyTrim;
  if (output_done.size() >= first + kSteadyTrim + 2) {
    const size_t last = output_done.size() - 1 - kSteadyTrim;
    const double seconds = std::chrono::duration<double>(output_done[last] - output_done[first]).count();
    if (seconds > 0) f.fps = static_cast<double>(last - first) / seconds;
  }
  return f;
}

void Report(benchmark::State& state, const RunFigures& f) {
  state.counters["fps"] = f.fps;
  state.counters["wall_fps"] = f.wall_fps;
  state.counters["latency_ms"] = f.latency_ms;
  state.counters["end_to_end_ms"] = f.end_to_end_ms;
  state.counters["frames"] = static_cast<double>(f.frames);
  state.counters["process_ms"] = f.process_ms;
  state.counters["display_ms"] = f.output_ms;
}

void BM_LiveSingleThread640x480(benchmark::State& state) {
  RunOnce(false);  // warm-up
  RunFigures f;
  for (auto _ : state) f = RunOnce(false);
  Report(state, f);
}
BENCHMARK(BM_LiveSingleThread640x480)->Unit(benchmark::kMillisecond)->Iterations(3)->UseRealTime();

void BM_LivePipelined640x480(benchmark::State& state) {
  RunOnce(true);  // warm-up
  RunFigures f;
  for (auto _ : state) f = RunOnce(true);
  Report(state, f);
}
BENCHMARK(BM_LivePipelined640x480)->Unit(benchmark::kMillisecond)->Iterations(3)->UseRealTime();

// Both runtimes back to back in each iteration; speedup = pipelined fps /
// single-thread fps (the goal: >= 1.6 on two cores).
void BM_LiveSpeedup640x480(benchmark::State& state) {
  RunOnce(false);
  RunOnce(true);
  double single_fps = 0, pipelined_fps = 0, single_wall = 0, pipelined_wall = 0;
  double single_e2e = 0, pipelined_e2e = 0, single_latency = 0, pipelined_latency = 0;
  int n = 0;
  for (auto _ : state) {
    const RunFigures s = RunOnce(false), p = RunOnce(true);
    single_fps += s.fps;
    pipelined_fps += p.fps;
    single_wall += s.wall_fps;
    pipelined_wall += p.wall_fps;
    single_e2e += s.end_to_end_ms;
    pipelined_e2e += p.end_to_end_ms;
    single_latency += s.latency_ms;
    pipelined_latency += p.latency_ms;
    ++n;
  }
  state.counters["single_fps"] = single_fps / n;
  state.counters["pipelined_fps"] = pipelined_fps / n;
  state.counters["single_end_to_end_ms"] = single_e2e / n;
  state.counters["pipelined_end_to_end_ms"] = pipelined_e2e / n;
  state.counters["single_latency_ms"] = single_latency / n;
  state.counters["pipelined_latency_ms"] = pipelined_latency / n;
  state.counters["speedup"] = pipelined_fps / single_fps;
  state.counters["wall_speedup"] = pipelined_wall / single_wall;
  // The stages' costs measured alone, and the speedup a three-stage
  // pipeline could reach at best with a core per stage: the sum of the
  // stages over the slowest one (the 1.6x needs no stage above
  // 62% of the total).
  const double capture_ms = CaptureMs();
  const RunFigures s = RunOnce(false);
  state.counters["capture_ms"] = capture_ms;
  state.counters["process_ms"] = s.process_ms;
  state.counters["display_ms"] = s.output_ms;
  state.counters["bound_speedup"] =
      (capture_ms + s.process_ms + s.output_ms) / std::max({capture_ms, s.process_ms, s.output_ms});
}
BENCHMARK(BM_LiveSpeedup640x480)->Unit(benchmark::kMillisecond)->Iterations(3)->UseRealTime();

}  // namespace
