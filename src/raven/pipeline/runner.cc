#include "raven/pipeline/runner.h"

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <exception>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <stdexcept>
#include <thread>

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


// A bounded FIFO between two threads. Push blocks while full (files:
// nothing is dropped); PushNewest replaces the oldest item instead (live
// cameras: the newest frame wins) and hands it back for recycling. Close()
// wakes everyone: further pushes fail, pops drain what is left, then fail.
template <class T>
class BoundedQueue {
 public:
  enum class Pop { kItem, kClosed, kTimeout };
  explicit BoundedQueue(size_t capacity) : capacity_(capacity) {}

  bool Push(T item) {
    std::unique_lock lock(mutex_);
    not_full_.wait(lock, [&] { return closed_ || items_.size() < capacity_; });
    if (closed_) return false;
    items_.push_back(std::move(item));
    not_empty_.notify_one();
    return true;
  }
  // Returns false when closed. evicted receives the replaced item, if any.
  bool PushNewest(T item, std::optional<T>& evicted) {
    std::unique_lock lock(mutex_);
    if (closed_) return false;
    if (items_.size() >= capacity_) {
      evicted.emplace(std::move(items_.front()));
      items_.pop_front();
    }
    items_.push_back(std::move(item));
    not_empty_.notify_one();
    return true;
  }
  // timeout < 0: wait for ever.
  Pop PopFor(T& out, std::chrono::milliseconds timeout) {
    std::unique_lock lock(mutex_);
    auto ready = [&] { return closed_ || !items_.empty(); };
    if (timeout.count() < 0) {
      not_empty_.wait(lock, ready);
    } else if (!not_empty_.wait_for(lock, timeout, ready)) {
      return Pop::kTimeout;
    }
    if (items_.empty()) return Pop::kClosed;
    out = std::move(items_.front());
    items_.pop_front();
    not_full_.notify_one();
    return Pop::kItem;
  }
  void Close() {
    std::lock_guard lock(mutex_);
    closed_ = true;
    not_empty_.notify_all();
    not_full_.notify_all();
  }

 private:
  const size_t capacity_;
  std::mutex mutex_;
  std::condition_variable not_empty_, not_full_;
  std::deque<T> items_;
  bool closed_ = false;
};

// The outputs of a run (lines, video, observer) and the statistics over the
// frames written: shared by both runtimes so that they write the same bytes.
class RunOutputs {
 public:
  RunOutputs(const RunOptions& options, const RunObserver& observer)
      : options_(options), observer_(observer) {
    if (!options.detections_path.empty()) {
      detections_.open(options.detections_path, std::ios::out | std::ios::trunc);
      if (!detections_) throw std::runtime_error(options.detections_path + ": cannot create file");
    }
    if (!options.video_path.empty()) video_.emplace(options.video_path, options.video_fps);
  }

  // Writes one processed frame; returns the observer's verdict (true: go on).
  bool Write(const StereoFrame& frame, int64_t index, double latency_ms,
             const PipelineFrameResult& result, const cv::Mat& matched_right,
             const cv::Mat& matched_left, Clock::time_point captured, int64_t frames_dropped,
             bool pipelined) {
    latencies_.push_back(latency_ms);
    DetectionFrame out;
    out.frame = index;
    out.latency_ms = latency_ms;
    out.objects = result.detections;
    summary_.detections += static_cast<int64_t>(out.objects.size());
    StageTimings& m = summary_.stage_ms_mean;
    m.rectify_ms += result.timings.rectify_ms;
    m.registration_ms += result.timings.registration_ms;
    m.features_ms += result.timings.features_ms;
    m.zoom_ms += result.timings.zoom_ms;
    m.correspondence_ms += result.timings.correspondence_ms;
    m.depth_ms += result.timings.depth_ms;
    m.total_ms += result.timings.total_ms;
    if (detections_.is_open()) {
      nlohmann::json line = ToJson(out);
      if (options_.stage_timings) line["timings_ms"] = TimingsJson(result.timings);
      if (result.registration.ran) {
        // An extension key (CONTRACT allows more keys): the registration
        // correction applied to this frame, in `raven register`'s convention.
        const RegistrationReport& r = result.registration;
        line["registration"] = {{"shift_px", r.shift_px}, {"roll_deg", r.roll_deg},
                                {"confidence", r.confidence}, {"applied", r.applied},
                                {"estimated", r.estimated}, {"held", r.held},
                                {"disparity_offset_px", r.disparity_offset_px}};
      }
      WriteJsonLine(detections_, line);
      if (!detections_) throw std::runtime_error(options_.detections_path + ": write failed");
    }
    if (video_) {
      char caption[96];
      std::snprintf(caption, sizeof caption, "frame %lld  %.2f ms  %zu objects",
                    static_cast<long long>(index), latency_ms, out.objects.size());
      annotate_.caption = caption;
      AnnotateObjects(matched_right, out.objects, annotate_, annotated_);
      video_->Write(annotated_);
    }
    ++summary_.frames_processed;
    bool go_on = true;
    if (observer_) {
      const RunFrameView view{frame,
                              result,
                              matched_right,
                              matched_left,
                              latency_ms,
                              Ms(Clock::now() - captured),
                              summary_.frames_processed,
                              frames_dropped,
                              pipelined};
      go_on = observer_(view);
    }
    end_to_end_.push_back(Ms(Clock::now() - captured));
    return go_on;
  }

  // Finalises the video, closes the lines and fills in the statistics.
  RunSummary Finish() {
    if (video_) {
      video_->Finish();
      summary_.video_path = options_.video_path;
    }
    if (detections_.is_open()) detections_.close();
    if (!latencies_.empty()) {
      const double n = static_cast<double>(latencies_.size());
      StageTimings& m = summary_.stage_ms_mean;
      m.rectify_ms /= n;
      m.registration_ms /= n;
      m.features_ms /= n;
      m.zoom_ms /= n;
      m.correspondence_ms /= n;
      m.depth_ms /= n;
      m.total_ms /= n;
      double sum = 0;
      for (double l : latencies_) sum += l;
      summary_.latency_ms_mean = sum / n;
      std::sort(latencies_.begin(), latencies_.end());
      summary_.latency_ms_median = latencies_[latencies_.size() / 2];
      summary_.latency_ms_p95 = Quantile95(latencies_);
      summary_.latency_ms_max = latencies_.back();
      sum = 0;
      for (double l : end_to_end_) sum += l;
      summary_.end_to_end_ms_mean = sum / static_cast<double>(end_to_end_.size());
      std::sort(end_to_end_.begin(), end_to_end_.end());
      summary_.end_to_end_ms_p95 = Quantile95(end_to_end_);
    }
    return summary_;
  }

  static double Ms(Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

 private:
  static double Quantile95(const std::vector<double>& sorted) {
    return sorted[std::min(sorted.size() - 1, static_cast<size_t>(0.95 * sorted.size()))];
  }

  const RunOptions& options_;
  const RunObserver& observer_;
  std::ofstream detections_;
  std::optional<VideoSink> video_;
  RunSummary summary_;
  std::vector<double> latencies_, end_to_end_;
  cv::Mat annotated_;
  AnnotateOptions annotate_;
};

// Paces reads to options.max_rate_fps (no-op at 0).
class Pacer {
 public:
  explicit Pacer(double fps)
      : period_(fps > 0 ? std::chrono::duration_cast<Clock::duration>(
                              std::chrono::duration<double>(1.0 / fps))
                        : Clock::duration::zero()) {}
  void Wait() {
    if (period_ == Clock::duration::zero()) return;
    const Clock::time_point now = Clock::now();
    if (next_ == Clock::time_point{} || now > next_ + period_) next_ = now;  // start, or fell behind
    std::this_thread::sleep_until(next_);
    next_ += period_;
  }

 private:
  Clock::duration period_;
  Clock::time_point next_{};
};

bool StopRequested(const RunOptions& options) {
  return options.stop != nullptr && options.stop->load(std::memory_order_relaxed);
}

std::string Seconds(double ms) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.1f s", ms / 1000.0);
  return buf;
}

std::string StallMessage(const std::string& source, double ms) {
  return "no pair from " + source + " for " + Seconds(ms) +
         " (camera stalled or disconnected?); still trying";
}

std::string StallEndReason(const std::string& source, double ms) {
  return "no pair from " + source + " for " + Seconds(ms) + ": source lost";
}

std::string ResumedMessage(const std::string& source, double ms) {
  return "pairs from " + source + " resumed after " + Seconds(ms);
}

RunSummary RunSingleThread(StereoSource& source, FramePipeline& pipeline, const RunOptions& options,
                           const RunProgress& progress, const RunWarning& warning,
                           const RunObserver& observer) {
  RunOutputs outputs(options, observer);
  const Clock::time_point run_start = Clock::now();
  StereoFrame frame;
  PipelineFrameResult result;
  Pacer pacer(options.max_rate_fps);
  int64_t processed = 0, skipped = 0;
  bool interrupted = false, observer_stop = false;
  std::string end_reason;
  const std::optional<int64_t> total = source.FrameCount();
  const cv::Mat no_image;  // RunFrameView::matched_left when not asked for
  const bool live = source.IsLive();
  // Stalls as in the pipelined runtime: the time spent in Read() since the
  // last good pair (a source that skips pair after pair, as a camera being
  // reopened does, is as stalled as one whose Read() blocks; processing and
  // pacing do not count), reported once until pairs resume; stall_end_ms
  // ends the run of a live source. Seen after each Read() returns.
  double waited_ms = 0;  // in Read() since the last good pair
  bool stall_reported = false;
  while (options.max_frames < 0 || processed < options.max_frames) {
    if (StopRequested(options)) {
      interrupted = true;
      break;
    }
    pacer.Wait();
    const Clock::time_point read_start = Clock::now();
    const ReadResult read = source.Read(frame);
    const Clock::time_point start = Clock::now();
    waited_ms += RunOutputs::Ms(start - read_start);
    if (warning)
      for (const std::string& notice : source.TakeNotices()) warning(notice);
    if (read.status == ReadStatus::kEnd) {
      end_reason = read.reason;
      break;
    }
    if (read.status == ReadStatus::kSkipped) {
      ++skipped;
      if (warning) warning("frame " + std::to_string(read.index) + " skipped: " + read.reason);
    }
    if (read.status != ReadStatus::kOk) {
      if (!stall_reported && options.stall_report_ms > 0 && waited_ms >= options.stall_report_ms) {
        stall_reported = true;
        if (warning) warning(StallMessage(source.Describe(), waited_ms));
      }
      if (live && options.stall_end_ms > 0 && waited_ms >= options.stall_end_ms) {
        end_reason = StallEndReason(source.Describe(), waited_ms);
        break;
      }
      continue;
    }
    if (!stall_reported && options.stall_report_ms > 0 && waited_ms >= options.stall_report_ms &&
        warning)
      // One Read() that blocked this long before it delivered: a stall too.
      warning(StallMessage(source.Describe(), waited_ms));
    if (stall_reported && warning) warning(ResumedMessage(source.Describe(), waited_ms));
    stall_reported = false;
    waited_ms = 0;
    // Latency: from both frames being in memory to the objects being known.
    try {
      pipeline.Process(frame.left, frame.right, result);
    } catch (const std::exception& e) {
      // A bad pair inside a run (issue 10) is skipped with a warning; one
      // that fails before any frame was processed is a configuration error
      // (a rig that does not fit the images) and ends the run.
      if (processed == 0) throw;
      ++skipped;
      if (warning) warning("frame " + std::to_string(read.index) + " skipped: " + e.what());
      continue;
    }
    const double latency_ms = RunOutputs::Ms(Clock::now() - start);
    ++processed;
    if (!outputs.Write(frame, read.index, latency_ms, result, pipeline.matched_right(),
                       options.observe_matched_left ? pipeline.matched_left() : no_image, start, 0,
                       false)) {
      observer_stop = true;
      if (progress) progress(processed, total);
      break;
    }
    if (progress) progress(processed, total);
  }
  RunSummary summary = outputs.Finish();
  summary.frames_skipped = skipped;
  summary.end_reason = end_reason;
  summary.interrupted = interrupted;
  summary.stopped_by_observer = observer_stop;
  summary.wall_s = std::chrono::duration<double>(Clock::now() - run_start).count();
  summary.fps = summary.wall_s > 0 ? static_cast<double>(summary.frames_processed) / summary.wall_s : 0;
  return summary;
}

// One pair on its way through the pipelined runtime; a fixed pool of them
// is recycled so that, once the size is stable, nothing is allocated per
// frame.
struct Packet {
  StereoFrame frame;
  int64_t index = -1;
  Clock::time_point captured;
  PipelineFrameResult result;
  cv::Mat matched_right;
  cv::Mat matched_left;  // only with RunOptions::observe_matched_left
  double latency_ms = 0;
};
using PacketPtr = std::unique_ptr<Packet>;

RunSummary RunThreaded(StereoSource& source, FramePipeline& pipeline, const RunOptions& options,
                       const RunProgress& progress, const RunWarning& warning,
                       const RunObserver& observer) {
  RunOutputs outputs(options, observer);
  const Clock::time_point run_start = Clock::now();
  const bool live = source.IsLive();
  const std::string description = source.Describe();  // Describe() is not called while reading
  const std::optional<int64_t> total = source.FrameCount();
  const size_t capacity = static_cast<size_t>(options.queue_capacity);
  const size_t in_capacity = live ? 1 : capacity;
  // One packet in each of the three stages plus the queues' worth.
  const size_t pool_size = in_capacity + capacity + 3;
  BoundedQueue<PacketPtr> free_packets(pool_size), captured(in_capacity), processed_q(capacity);
  for (size_t i = 0; i < pool_size; ++i) free_packets.Push(std::make_unique<Packet>());

  std::atomic<bool> cancel{false}, output_stop{false};
  std::atomic<int64_t> dropped{0};
  std::mutex shared_mutex;  // guards the fields below, written by the capture thread
  std::vector<std::string> capture_warnings;
  std::string end_reason;
  int64_t skipped = 0;
  std::exception_ptr capture_error;
  constexpr auto kForever = std::chrono::milliseconds(-1);

  std::thread capture_thread([&] {
    try {
      Pacer pacer(options.max_rate_fps);
      while (!cancel.load() && !StopRequested(options)) {
        PacketPtr p;
        if (free_packets.PopFor(p, kForever) != BoundedQueue<PacketPtr>::Pop::kItem) break;
        pacer.Wait();
        const ReadResult read = source.Read(p->frame);
        if (std::vector<std::string> notices = source.TakeNotices(); !notices.empty()) {
          std::lock_guard lock(shared_mutex);
          for (std::string& notice : notices) capture_warnings.push_back(std::move(notice));
        }
        if (read.status == ReadStatus::kEnd) {
          std::lock_guard lock(shared_mutex);
          end_reason = read.reason;
          break;
        }
        if (read.status == ReadStatus::kSkipped) {
          {
            std::lock_guard lock(shared_mutex);
            ++skipped;
            capture_warnings.push_back("frame " + std::to_string(read.index) +
                                       " skipped: " + read.reason);
          }
          free_packets.Push(std::move(p));
          continue;
        }
        p->index = read.index;
        p->captured = Clock::now();
        if (live) {
          std::optional<PacketPtr> evicted;
          if (!captured.PushNewest(std::move(p), evicted)) break;
          if (evicted) {
            dropped.fetch_add(1);
            free_packets.Push(std::move(*evicted));
          }
        } else if (!captured.Push(std::move(p))) {
          break;
        }
      }
    } catch (...) {
      std::lock_guard lock(shared_mutex);
      capture_error = std::current_exception();
    }
    captured.Close();
  });

  // Processing on its own thread; output (lines, video, the observer: the
  // display) on the calling thread, because GUI toolkits (Qt behind
  // highgui) must be driven from the thread that created them.
  std::atomic<int64_t> processed_count{0};
  std::atomic<bool> interrupted{false};
  std::string stall_reason;           // written by the processing thread before it closes processed_q
  std::exception_ptr process_error;   // likewise
  auto post_warning = [&](std::string line) {
    std::lock_guard lock(shared_mutex);
    capture_warnings.push_back(std::move(line));
  };
  std::thread process_thread([&] {
    try {
      Clock::time_point last_pair = Clock::now();
      bool stall_reported = false;
      // Wake often enough to see the stop flag and to report a stall on time.
      const auto poll = std::chrono::milliseconds(
          std::max(1, std::min(50, options.stall_report_ms > 0 ? options.stall_report_ms : 50)));
      int64_t processed = 0;
      while (options.max_frames < 0 || processed < options.max_frames) {
        if (StopRequested(options)) {
          interrupted.store(true);
          break;
        }
        if (output_stop.load()) break;
        PacketPtr p;
        const auto status = captured.PopFor(p, poll);
        if (status == BoundedQueue<PacketPtr>::Pop::kClosed) break;
        const Clock::time_point now = Clock::now();
        if (status == BoundedQueue<PacketPtr>::Pop::kTimeout) {
          const double waited_ms = RunOutputs::Ms(now - last_pair);
          if (!stall_reported && options.stall_report_ms > 0 && waited_ms >= options.stall_report_ms) {
            stall_reported = true;
            post_warning(StallMessage(description, waited_ms));
          }
          if (live && options.stall_end_ms > 0 && waited_ms >= options.stall_end_ms) {
            stall_reason = StallEndReason(description, waited_ms);
            break;
          }
          continue;
        }
        if (stall_reported) post_warning(ResumedMessage(description, RunOutputs::Ms(now - last_pair)));
        stall_reported = false;
        last_pair = now;
        if (StopRequested(options)) {  // arrived while the stop was requested: not started
          interrupted.store(true);
          free_packets.Push(std::move(p));
          break;
        }
        try {
          pipeline.Process(p->frame.left, p->frame.right, p->result);
        } catch (const std::exception& e) {
          // As in the single-thread loop: skipped with a warning once a frame
          // has been processed, fatal before.
          if (processed == 0) throw;
          {
            std::lock_guard lock(shared_mutex);
            ++skipped;
          }
          post_warning("frame " + std::to_string(p->index) + " skipped: " + e.what());
          free_packets.Push(std::move(p));
          continue;
        }
        // Latency: from both frames being in memory (captured) to the objects
        // being known, the capture queue's wait included.
        p->latency_ms = RunOutputs::Ms(Clock::now() - p->captured);
        pipeline.matched_right().copyTo(p->matched_right);
        if (options.observe_matched_left) pipeline.matched_left().copyTo(p->matched_left);
        ++processed;
        processed_count.store(processed);
        if (!processed_q.Push(std::move(p))) break;
      }
    } catch (...) {
      process_error = std::current_exception();
    }
    cancel.store(true);
    captured.Close();
    processed_q.Close();
  });

  auto drain_warnings = [&] {
    std::vector<std::string> lines;
    {
      std::lock_guard lock(shared_mutex);
      lines.swap(capture_warnings);
    }
    if (warning)
      for (const std::string& line : lines) warning(line);
  };
  std::exception_ptr output_error;
  int64_t written = 0;
  for (;;) {
    PacketPtr p;
    const auto status = processed_q.PopFor(p, std::chrono::milliseconds(20));
    drain_warnings();
    if (status == BoundedQueue<PacketPtr>::Pop::kClosed) break;
    if (status == BoundedQueue<PacketPtr>::Pop::kTimeout) continue;
    // Once the observer said stop (or an output failed), the frames still
    // queued are not written: the observer is never called again.
    if (!output_error && !output_stop.load()) {
      try {
        if (!outputs.Write(p->frame, p->index, p->latency_ms, p->result, p->matched_right,
                           p->matched_left, p->captured, dropped.load(), true))
          output_stop.store(true);
        ++written;
        if (progress) progress(written, total);
      } catch (...) {
        output_error = std::current_exception();
        output_stop.store(true);
      }
    }
    free_packets.Push(std::move(p));
  }
  // Shut down: capture stops at its next check (a Read in progress is
  // finished first: sources bound it by their grab timeouts); every
  // processed frame has been written; then the files are closed.
  cancel.store(true);
  captured.Close();
  free_packets.Close();
  process_thread.join();
  capture_thread.join();
  drain_warnings();
  if (process_error) std::rethrow_exception(process_error);
  if (output_error) std::rethrow_exception(output_error);
  if (capture_error) std::rethrow_exception(capture_error);
  RunSummary summary = outputs.Finish();
  summary.frames_skipped = skipped;
  summary.end_reason = stall_reason.empty() ? end_reason : stall_reason;
  summary.frames_dropped = dropped.load();
  summary.interrupted = interrupted.load();
  summary.stopped_by_observer = output_stop.load() && !output_error;
  summary.wall_s = std::chrono::duration<double>(Clock::now() - run_start).count();
  summary.fps = summary.wall_s > 0 ? static_cast<double>(summary.frames_processed) / summary.wall_s : 0;
  return summary;
}

}  // namespace

std::string RunOptions::Check() const {
  if (!(video_fps > 0 && video_fps <= 1000)) return "video_fps: must be in (0, 1000]";
  if (queue_capacity < 1 || queue_capacity > 64)
    return "queue_capacity: must be in [1, 64], got " + std::to_string(queue_capacity);
  if (!(max_rate_fps >= 0 && max_rate_fps <= 10000)) return "max_rate_fps: must be in [0, 10000]";
  if (stall_report_ms < 0) return "stall_report_ms: must be >= 0";
  if (stall_end_ms < 0) return "stall_end_ms: must be >= 0";
  return {};
}

RunSummary RunPipeline(StereoSource& source, FramePipeline& pipeline, const RunOptions& options,
                       const RunProgress& progress, const RunWarning& warning,
                       const RunObserver& observer) {
  if (const std::string e = options.Check(); !e.empty()) throw std::invalid_argument(e);
  return options.pipelined ? RunThreaded(source, pipeline, options, progress, warning, observer)
                           : RunSingleThread(source, pipeline, options, progress, warning, observer);
}

}  // namespace raven
