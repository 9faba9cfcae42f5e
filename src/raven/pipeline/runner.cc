#include "raven/pipeline/runner.h"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include <nlohmann/json.hpp>
#include <opencv2/videoio.hpp>

#include "raven/io/records.h"
#include "raven/view/annotate.h"

namespace raven {
namespace {

using Clock = std::chrono::steady_clock;

// The annotated video: opened on the first frame (its size is known then),
// written to a temporary name, renamed on Finish(), removed otherwise.
class VideoSink {
 public:
  VideoSink(std::string path, double fps) : path_(std::move(path)), fps_(fps) {
    std::filesystem::path p(path_);
    std::string name = ".";  // appended piecewise: GCC 12 misreports "." + string (-Wrestrict)
    name += p.stem().string();
    name += ".partial";
    name += p.extension().string();
    temp_ = (p.parent_path() / name).string();
  }
  ~VideoSink() {
    if (!finished_) {
      writer_.release();
      std::error_code ignored;
      std::filesystem::remove(temp_, ignored);
    }
  }
  void Write(const cv::Mat& frame) {
    if (!writer_.isOpened()) {
      const int fourcc = cv::VideoWriter::fourcc('m', 'p', '4', 'v');
      const std::string ext = std::filesystem::path(path_).extension().string();
      const int code = (ext == ".avi") ? cv::VideoWriter::fourcc('M', 'J', 'P', 'G') : fourcc;
      if (!writer_.open(temp_, code, fps_, frame.size(), true))
        throw std::runtime_error(path_ + ": cannot open a video writer (try a .avi file name)");
    }
    writer_.write(frame);
  }
  void Finish() {
    if (!writer_.isOpened()) return;
    writer_.release();
    std::error_code ec;
    std::filesystem::rename(temp_, path_, ec);
    if (ec) throw std::runtime_error(path_ + ": cannot rename the finished video: " + ec.message());
    finished_ = true;
  }

 private:
  std::string path_, temp_;
  double fps_;
  cv::VideoWriter writer_;
  bool finished_ = false;
};

nlohmann::json TimingsJson(const StageTimings& t) {
  return {{"rectify", t.rectify_ms}, {"registration", t.registration_ms},
          {"features", t.features_ms}, {"zoom", t.zoom_ms},
          {"correspondence", t.correspondence_ms}, {"depth", t.depth_ms}, {"total", t.total_ms}};
}

}  // namespace

std::string RunOptions::Check() const {
  if (!(video_fps > 0 && video_fps <= 1000)) return "video_fps: must be in (0, 1000]";
  return {};
}

RunSummary RunPipeline(StereoSource& source, FramePipeline& pipeline, const RunOptions& options,
                       const RunProgress& progress, const RunWarning& warning) {
  if (const std::string e = options.Check(); !e.empty()) throw std::invalid_argument(e);
  std::ofstream detections;
  if (!options.detections_path.empty()) {
    detections.open(options.detections_path, std::ios::out | std::ios::trunc);
    if (!detections) throw std::runtime_error(options.detections_path + ": cannot create file");
  }
  std::optional<VideoSink> video;
  if (!options.video_path.empty()) video.emplace(options.video_path, options.video_fps);

  RunSummary summary;
  StereoFrame frame;
  PipelineFrameResult result;
  std::vector<double> latencies;
  cv::Mat annotated;
  AnnotateOptions annotate;
  const std::optional<int64_t> total = source.FrameCount();
  while (options.max_frames < 0 || summary.frames_processed < options.max_frames) {
    const ReadResult read = source.Read(frame);
    if (read.status == ReadStatus::kEnd) {
      summary.end_reason = read.reason;
      break;
    }
    if (read.status == ReadStatus::kSkipped) {
      ++summary.frames_skipped;
      if (warning) warning("frame " + std::to_string(read.index) + " skipped: " + read.reason);
      continue;
    }
    // Latency: from both frames being in memory to the objects being known.
    const Clock::time_point start = Clock::now();
    pipeline.Process(frame.left, frame.right, result);
    const double latency_ms = std::chrono::duration<double, std::milli>(Clock::now() - start).count();
    latencies.push_back(latency_ms);

    DetectionFrame out;
    out.frame = read.index;
    out.latency_ms = latency_ms;
    out.objects = result.detections;
    summary.detections += static_cast<int64_t>(out.objects.size());
    StageTimings& m = summary.stage_ms_mean;
    m.rectify_ms += result.timings.rectify_ms;
    m.registration_ms += result.timings.registration_ms;
    m.features_ms += result.timings.features_ms;
    m.zoom_ms += result.timings.zoom_ms;
    m.correspondence_ms += result.timings.correspondence_ms;
    m.depth_ms += result.timings.depth_ms;
    m.total_ms += result.timings.total_ms;
    if (detections.is_open()) {
      nlohmann::json line = ToJson(out);
      if (options.stage_timings) line["timings_ms"] = TimingsJson(result.timings);
      if (result.registration.ran) {
        // An extension key (CONTRACT allows more keys): the registration
        // correction applied to this frame, in `raven register`'s convention.
        const RegistrationReport& r = result.registration;
        line["registration"] = {{"shift_px", r.shift_px}, {"roll_deg", r.roll_deg},
                                {"confidence", r.confidence}, {"applied", r.applied},
                                {"estimated", r.estimated}, {"held", r.held},
                                {"disparity_offset_px", r.disparity_offset_px}};
      }
      WriteJsonLine(detections, line);
      if (!detections) throw std::runtime_error(options.detections_path + ": write failed");
    }
    if (video) {
      char caption[96];
      std::snprintf(caption, sizeof caption, "frame %lld  %.2f ms  %zu objects",
                    static_cast<long long>(read.index), latency_ms, out.objects.size());
      annotate.caption = caption;
      AnnotateObjects(pipeline.matched_right(), out.objects, annotate, annotated);
      video->Write(annotated);
    }
    ++summary.frames_processed;
    if (progress) progress(summary.frames_processed, total);
  }
  if (video) {
    video->Finish();
    summary.video_path = options.video_path;
  }
  if (!latencies.empty()) {
    const double n = static_cast<double>(latencies.size());
    StageTimings& m = summary.stage_ms_mean;
    m.rectify_ms /= n;
    m.registration_ms /= n;
    m.features_ms /= n;
    m.zoom_ms /= n;
    m.correspondence_ms /= n;
    m.depth_ms /= n;
    m.total_ms /= n;
    double sum = 0;
    for (double l : latencies) sum += l;
    summary.latency_ms_mean = sum / n;
    std::sort(latencies.begin(), latencies.end());
    summary.latency_ms_median = latencies[latencies.size() / 2];
    summary.latency_ms_p95 = latencies[std::min(latencies.size() - 1,
                                                static_cast<size_t>(0.95 * latencies.size()))];
    summary.latency_ms_max = latencies.back();
  }
  return summary;
}

}  // namespace raven
