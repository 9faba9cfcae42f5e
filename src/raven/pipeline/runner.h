// Running the pipeline over a stereo source: the body of `raven run`.
// Reads pairs, processes each, writes one detections JSON line per
// processed frame (flushed as written, CONTRACT), optionally an annotated
// video; skipped pairs are reported through the warning callback and
// counted, never mis-paired (3.3).
//
// Two runtimes, same outputs:
//   - single-thread (the default): read, process, write, observe, in turn;
//   - pipelined (RunOptions::pipelined, the thesis's dual-processing
//     recommendation, 3.3 / Figure 3.3): a capture thread reads pairs into a
//     bounded queue, the calling thread processes them, an output thread
//     writes the lines, the video and calls the observer (the live display,
//     the recorder). For files nothing is dropped and the lines are
//     identical to the single-thread run (except latency_ms); for live
//     sources (cameras) the newest frame wins: a pair captured while the
//     queue is full replaces the oldest waiting one, and the drop is counted.
// Both stop cleanly on RunOptions::stop (a signal handler's flag): the frame
// being processed is finished and written, files are closed, the video is
// finalised.
#pragma once

#include <atomic>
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
  // Capture, processing and output (writing, display, recording) on three
  // threads with bounded queues (see the top of this file).
  bool pipelined = false;
  // Pipelined: pairs waiting between capture and processing, and processed
  // frames waiting for output. 2 lets capture run one frame ahead of a
  // stage that is momentarily slow without letting latency grow; live
  // sources always use 1 between capture and processing (newest wins).
  int queue_capacity = 2;
  // When non-null and set (by a SIGINT/SIGTERM handler, or another thread),
  // the run finishes the frame in hand and ends; RunSummary::interrupted.
  const std::atomic<bool>* stop = nullptr;
  // Pace the reading: at most this many pairs per second (replaying a
  // recording in real time), frames per second; 0: as fast as possible.
  double max_rate_fps = 0;
  // No pair from the source for this long is reported through the warning
  // callback (a stalled or disconnected camera), milliseconds; "within a
  // second" of the fault. Frames arriving again are reported too. Both
  // runtimes; the single-thread one sees the time only when a Read()
  // returns (sources bound their Read(): grab timeouts, reopen backoff).
  // 0: no report.
  int stall_report_ms = 500;
  // Live sources (cameras): no pair for this long ends the run cleanly
  // (end_reason says why), milliseconds; the source's own grab retries and
  // camera reopening (SourceOptions) run meanwhile. Both runtimes. Files are
  // read to their end however slowly (their stream ends by itself). 0: wait
  // for ever.
  int stall_end_ms = 5000;
  // Hand the observer the pipeline's matched left image too
  // (RunFrameView::matched_left; empty when false): the dense depth view
  // matches the same rectified, registration-corrected pair as the boxes.
  // Pipelined, it costs one image copy per frame, so it is asked for.
  bool observe_matched_left = false;
  std::string Check() const;
};

// One processed frame as the observer sees it. Everything referenced is
// valid only during the call.
struct RunFrameView {
  const StereoFrame& frame;              // the raw pair (left, right, names, index)
  const PipelineFrameResult& result;     // detections, stage timings, counts
  const cv::Mat& matched_right;          // the image the boxes are in (rectified or raw)
  // Its partner as the pipeline matched it (FramePipeline::matched_left());
  // empty unless RunOptions::observe_matched_left.
  const cv::Mat& matched_left;
  double latency_ms = 0;                 // CONTRACT latency of this frame
  double capture_to_output_ms = 0;       // pair in memory -> this call (queues included)
  int64_t frames_processed = 0;          // including this one
  int64_t frames_dropped = 0;            // live sources: pairs replaced so far (newest wins)
  bool pipelined = false;
};

// Called once per processed frame after its line is written, on the output
// thread (pipelined) or the calling thread. Returns false to end the run
// (the display's quit key). Exceptions propagate out of RunPipeline.
using RunObserver = std::function<bool(const RunFrameView& view)>;

struct RunSummary {
  int64_t frames_processed = 0;
  int64_t frames_skipped = 0;
  int64_t detections = 0;
  double latency_ms_mean = 0, latency_ms_median = 0, latency_ms_p95 = 0, latency_ms_max = 0;
  StageTimings stage_ms_mean;        // mean per stage over the processed frames
  std::string end_reason;            // why the source ended early, else empty
  std::string video_path;            // written video, empty when none
  int64_t frames_dropped = 0;        // live sources, pipelined: newest-wins replacements
  bool interrupted = false;          // ended by RunOptions::stop
  bool stopped_by_observer = false;  // the observer returned false
  // Pair in memory -> its output done (queues included), milliseconds.
  double end_to_end_ms_mean = 0, end_to_end_ms_p95 = 0;
  double wall_s = 0;                 // the run's duration, seconds
  double fps = 0;                    // frames_processed / wall_s
};

using RunProgress = std::function<void(int64_t frames_done, std::optional<int64_t> total)>;
// Warnings (skipped pairs, stalls, the source's notices such as "cam:1 lost,
// reopening (attempt 2)" and "cam:1 back") arrive on the calling thread;
// progress too.
using RunWarning = std::function<void(const std::string& line)>;

// Throws std::runtime_error when an output cannot be written (naming it).
// The annotated video is written to a temporary file and renamed when the
// run completes (a failed run leaves no half video).
// The observer, when given, sees every processed frame (see RunObserver).
RunSummary RunPipeline(StereoSource& source, FramePipeline& pipeline, const RunOptions& options,
                       const RunProgress& progress = {}, const RunWarning& warning = {},
                       const RunObserver& observer = {});

}  // namespace raven
