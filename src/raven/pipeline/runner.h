// Running the pipeline over a stereo source: the body of `raven run`.
// Reads pairs, processes each, writes one detections JSON line per
// processed frame (flushed as written, CONTRACT), optionally an annotated
// video; skipped pairs are reported through the warning callback and
// counted, never mis-paired (3.3).
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "raven/pipeline/frame_pipeline.h"
#include "raven/source/stereo_source.h"

namespace raven {

struct RunOptions {
  std::string detections_path;  // empty: no JSON lines
  std::string video_path;       // empty: no annotated video
  double video_fps = 10.0;      // frames per second of the annotated video
  int64_t max_frames = -1;      // stop after this many processed frames; < 0: all
  bool stage_timings = false;   // add "timings_ms" (per stage) to every line
  std::string Check() const;
};

struct RunSummary {
  int64_t frames_processed = 0;
  int64_t frames_skipped = 0;
  int64_t detections = 0;
  double latency_ms_mean = 0, latency_ms_median = 0, latency_ms_p95 = 0, latency_ms_max = 0;
  StageTimings stage_ms_mean;        // mean per stage over the processed frames
  std::string end_reason;            // why the source ended early, else empty
  std::string video_path;            // written video, empty when none
};

using RunProgress = std::function<void(int64_t frames_done, std::optional<int64_t> total)>;
using RunWarning = std::function<void(const std::string& line)>;

// Throws std::runtime_error when an output cannot be written (naming it).
// The annotated video is written to a temporary file and renamed when the
// run completes (a failed run leaves no half video).
RunSummary RunPipeline(StereoSource& source, FramePipeline& pipeline, const RunOptions& options,
                       const RunProgress& progress = {}, const RunWarning& warning = {});

}  // namespace raven
