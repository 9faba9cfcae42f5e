#include "raven/source/frame_grabber.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <thread>
#include <vector>

#include <opencv2/videoio.hpp>
#include <opencv2/videoio/registry.hpp>

#include "raven/source/source_internal.h"
#include "raven/core/supplementary_gray.h"

namespace raven {
namespace {

using source_internal::SizeString;

std::string FormatMs(double ms) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.1f", ms);
  return text;
}

// "data/left.avi" -> "left.avi"; "cam:0" stays "cam:0".
std::string ShortName(const std::string& name) {
  const std::string file = std::filesystem::path(name).filename().string();
  return file.empty() ? name : file;
}

void CheckGrabbers(const std::unique_ptr<FrameGrabber>& left,
                   const std::unique_ptr<FrameGrabber>& right, const char* function) {
  if (!left || !right)
    throw std::invalid_argument(std::string(function) + ": left and right grabbers are required");
}

// What the video and camera sources share once both frames are retrieved:
// conversion to BGR, the size checks and the supplementary grayscale images
// (3.3). Returns empty or the reason the pair is skipped.
struct PairFinisher {
  cv::Mat left_raw, right_raw;  // as retrieved from the backends
  cv::Mat scratch;              // 16-bit to 8-bit intermediate

  std::string Finish(const std::string& left_name, const std::string& right_name,
                     const SourceOptions& options, StereoFrame& frame) {
    std::string error = source_internal::ToBgr8(left_raw, scratch, frame.left);
    if (!error.empty()) return left_name + ": " + error;
    error = source_internal::ToBgr8(right_raw, scratch, frame.right);
    if (!error.empty()) return right_name + ": " + error;
    error = source_internal::CheckPairSize(frame.left.size(), left_name, frame.right.size(),
                                           right_name, options);
    if (!error.empty()) return error;
    SupplementaryGray(frame.left, frame.left_gray);
    SupplementaryGray(frame.right, frame.right_gray);
    frame.left_name = left_name;
    frame.right_name = right_name;
    return {};
  }
};

// ---------------------------------------------------------------------------
// Cameras: the capture discipline of thesis 3.3.

class CameraPairSource : public StereoSource {
 public:
  CameraPairSource(std::unique_ptr<FrameGrabber> left, std::unique_ptr<FrameGrabber> right,
                   const SourceOptions& options, SteadyClockFn now, CameraReopen reopen)
      : options_(options), now_(std::move(now)), sleep_(std::move(reopen.sleep)) {
    if (!now_) now_ = [] { return std::chrono::steady_clock::now(); };
    if (!sleep_) sleep_ = [](std::chrono::steady_clock::duration d) { std::this_thread::sleep_for(d); };
    // Names are kept apart from the grabbers: a lost camera has none.
    left_.name = left->Name();
    right_.name = right->Name();
    left_.grabber = std::move(left);
    right_.grabber = std::move(right);
    left_.reopen = std::move(reopen.left);
    right_.reopen = std::move(reopen.right);
  }

  ReadResult Read(StereoFrame& frame) override {
    if (ended_) return {ReadStatus::kEnd, next_, end_reason_};
    if (consecutive_skips_ >= options_.max_consecutive_skips) {
      ended_ = true;
      end_reason_ = Describe() + ": " + std::to_string(consecutive_skips_) +
                    " pairs in a row skipped, camera lost? last: " + last_skip_reason_;
      return {ReadStatus::kEnd, next_, end_reason_};
    }
    const int64_t index = next_++;
    frame.index = index;
    std::string reason = ReopenLostCameras();
    if (reason.empty()) reason = CapturePair(frame);
    if (!reason.empty()) {
      ++stats_.frames_skipped;
      ++consecutive_skips_;
      last_skip_reason_ = "pair " + std::to_string(index) + ": " + reason;
      return {ReadStatus::kSkipped, index, last_skip_reason_};
    }
    consecutive_skips_ = 0;
    ++stats_.frames_read;
    // A reopened camera is only "back" once it has delivered its half of a
    // pair: opening is not enough (a stalled device may open and stay mute).
    for (Camera* camera : {&left_, &right_}) {
      if (camera->attempts == 0) continue;
      char away[32];
      std::snprintf(away, sizeof away, "%.1f s",
                    std::chrono::duration<double>(now_() - camera->lost_at).count());
      notices_.push_back(camera->name + " back (reopened on attempt " +
                         std::to_string(camera->attempts) + ", " + away + " after it was lost)");
      camera->attempts = 0;
    }
    return {ReadStatus::kOk, index, {}};
  }

  std::string Describe() const override {
    return "cameras " + left_.name + " + " + right_.name;
  }

  bool IsLive() const override { return true; }

 private:
  using TimePoint = std::chrono::steady_clock::time_point;

  // One camera and its fault state.
  struct Camera {
    std::unique_ptr<FrameGrabber> grabber;  // null while lost
    std::string name;                       // "cam:1"
    FrameGrabberFactory reopen;             // empty: never reopened
    int64_t grabs = 0;                      // successful grabs, across reopens (frame names)
    int failed_in_a_row = 0;                // Grab() false since the last frame it delivered
    int attempts = 0;                       // reopen attempts since it was lost; 0: not lost
    TimePoint lost_at{}, next_attempt{};
  };

  bool CanReopen(const Camera& camera) const {
    return options_.reopen_after_failed_grabs > 0 && static_cast<bool>(camera.reopen);
  }

  // The wait after failed reopen attempt k (k >= 1): reopen_backoff_ms,
  // doubled per attempt, at most reopen_backoff_max_ms.
  std::chrono::milliseconds Backoff(int attempt) const {
    int64_t ms = options_.reopen_backoff_ms;
    for (int k = 1; k < attempt && ms < options_.reopen_backoff_max_ms; ++k) ms *= 2;
    return std::chrono::milliseconds(std::min<int64_t>(ms, options_.reopen_backoff_max_ms));
  }

  // Releases a camera taken as disconnected, so that the device is free to
  // be opened again, and schedules the first (or next) reopen attempt.
  void Release(Camera& camera) {
    camera.grabber.reset();
    const TimePoint now = now_();
    if (camera.attempts == 0) {
      camera.lost_at = now;
      camera.next_attempt = now;
    } else {
      // Reopened, but failing again: back off as after a failed attempt.
      camera.next_attempt = now + Backoff(camera.attempts);
    }
  }

  // Opens the lost cameras again, each after its backoff. Returns empty when
  // both cameras have a grabber, else why this pair is skipped.
  std::string ReopenLostCameras() {
    std::string reason;
    for (Camera* camera : {&left_, &right_}) {
      if (camera->grabber) continue;
      const TimePoint now = now_();
      if (now < camera->next_attempt) sleep_(camera->next_attempt - now);
      const int attempt = ++camera->attempts;
      ++stats_.reopen_attempts;
      notices_.push_back(camera->name + " lost, reopening (attempt " + std::to_string(attempt) + ")");
      std::string failure;
      try {
        camera->grabber = camera->reopen();
        if (!camera->grabber) failure = "no camera returned";
      } catch (const std::exception& e) {
        failure = e.what();
      }
      if (failure.empty()) {
        ++stats_.reopens;
        camera->failed_in_a_row = 0;
        continue;
      }
      const std::chrono::milliseconds wait = Backoff(attempt);
      camera->next_attempt = now_() + wait;
      if (!reason.empty()) reason += "; ";
      reason += camera->name + " reopen attempt " + std::to_string(attempt) + " failed (" + failure +
                "), next in " + std::to_string(wait.count()) + " ms";
    }
    return reason;
  }

  // One grab, timed. Returns empty, or what went wrong.
  std::string TimedGrab(Camera& camera) {
    const auto start = now_();
    const bool ok = camera.grabber->Grab();
    const double elapsed_ms =
        std::chrono::duration<double, std::milli>(now_() - start).count();
    if (!ok) {
      ++camera.failed_in_a_row;
      return camera.name + " grab failed";
    }
    camera.failed_in_a_row = 0;
    ++camera.grabs;
    // A late frame is refused even though it arrived: the thesis treats a
    // capture over the board's timeout as failed and recaptures (3.3), and
    // a late right frame would be far from its left partner in time.
    if (elapsed_ms > options_.grab_timeout_ms)
      return camera.name + " grab took " + FormatMs(elapsed_ms) + " ms, over grab_timeout_ms " +
             std::to_string(options_.grab_timeout_ms);
    return {};
  }

  // After a failed grab: when the camera has failed often enough in a row to
  // be taken as disconnected, releases it and returns why the pair ends
  // here (retrying a released camera is pointless); else empty.
  std::string LostAfter(Camera& camera, const std::string& failure) {
    if (!CanReopen(camera) || camera.failed_in_a_row < options_.reopen_after_failed_grabs) return {};
    Release(camera);
    return camera.name + " lost: " + std::to_string(camera.failed_in_a_row) +
           " grabs in a row failed (last: " + failure + "); released, to be reopened";
  }

  // Fills frame; returns empty or why the pair is skipped.
  std::string CapturePair(StereoFrame& frame) {
    const int attempts = 1 + options_.max_grab_retries;
    std::string failure;
    for (int attempt = 0; attempt < attempts; ++attempt) {
      if (attempt > 0) ++stats_.grab_retries;
      // Left first (Figure 3.3), then right, both before either retrieve:
      // grab() latches the exposure, retrieve() only decodes it.
      failure = TimedGrab(left_);
      if (!failure.empty()) {
        if (std::string lost = LostAfter(left_, failure); !lost.empty()) return lost;
        continue;
      }
      failure = TimedGrab(right_);
      if (!failure.empty()) {
        // Never keep this left frame for a later right one: the two would
        // not be the same instant. Start the pair again from the left.
        ++stats_.left_discarded;
        if (std::string lost = LostAfter(right_, failure); !lost.empty())
          return lost + " (" + left_.name + " frame discarded)";
        failure += " after a good " + left_.name + " grab (left frame discarded)";
        continue;
      }
      if (!left_.grabber->Retrieve(finisher_.left_raw)) {
        failure = left_.name + " retrieve failed (frame could not be decoded)";
        continue;
      }
      if (!right_.grabber->Retrieve(finisher_.right_raw)) {
        failure = right_.name + " retrieve failed (frame could not be decoded)";
        continue;
      }
      // Sizes and conversion are not retried: a camera that delivers the
      // wrong size will go on doing so.
      return finisher_.Finish(left_.name + "#" + std::to_string(left_.grabs - 1),
                              right_.name + "#" + std::to_string(right_.grabs - 1), options_,
                              frame);
    }
    return "no pair in " + std::to_string(attempts) + " attempt" + (attempts > 1 ? "s" : "") +
           "; last: " + failure;
  }

  Camera left_, right_;
  SourceOptions options_;
  SteadyClockFn now_;
  SleepFn sleep_;
  PairFinisher finisher_;
  int64_t next_ = 0;
  int consecutive_skips_ = 0;
  std::string last_skip_reason_;
  bool ended_ = false;
  std::string end_reason_;
};

// ---------------------------------------------------------------------------
// Video files in lock step.

class VideoPairSource : public StereoSource {
 public:
  VideoPairSource(std::unique_ptr<FrameGrabber> left, std::unique_ptr<FrameGrabber> right,
                  const SourceOptions& options)
      : left_(std::move(left)), right_(std::move(right)), options_(options) {
    left_start_ = left_->Position().value_or(0);
    right_start_ = right_->Position().value_or(0);
  }

  ReadResult Read(StereoFrame& frame) override {
    if (ended_) return {ReadStatus::kEnd, next_, end_reason_};
    const int64_t index = next_;
    // Both grabs first, so that the end of one file is seen together with
    // the state of the other (for the reason).
    const bool left_ok = left_->Grab();
    const bool right_ok = right_->Grab();
    if (!left_ok || !right_ok) return End(EndReason(left_ok, right_ok, index));
    ++next_;
    frame.index = index;
    // A backend that drops an undecodable frame internally moves on to the
    // next one; comparing positions catches the two files drifting apart.
    const std::optional<int64_t> left_pos = left_->Position();
    const std::optional<int64_t> right_pos = right_->Position();
    if (left_pos && right_pos && *left_pos - left_start_ != *right_pos - right_start_)
      return End("lost lock step at pair " + std::to_string(index) + ": " + left_->Name() +
                 " is at frame " + std::to_string(*left_pos - left_start_) + " but " +
                 right_->Name() + " at frame " + std::to_string(*right_pos - right_start_));
    const std::string left_name = ShortName(left_->Name()) + "#" + std::to_string(index);
    const std::string right_name = ShortName(right_->Name()) + "#" + std::to_string(index);
    std::string reason;
    // Grabbed but undecodable: both files have consumed this frame, so they
    // stay in step and the stream can go on.
    if (!left_->Retrieve(finisher_.left_raw))
      reason = left_name + ": frame could not be decoded";
    else if (!right_->Retrieve(finisher_.right_raw))
      reason = right_name + ": frame could not be decoded";
    else
      reason = finisher_.Finish(left_name, right_name, options_, frame);
    if (!reason.empty()) {
      ++stats_.frames_skipped;
      return {ReadStatus::kSkipped, index, std::move(reason)};
    }
    ++stats_.frames_read;
    return {ReadStatus::kOk, index, {}};
  }

  std::optional<int64_t> FrameCount() const override {
    const std::optional<int64_t> left = left_->FrameCount();
    const std::optional<int64_t> right = right_->FrameCount();
    if (!left || !right) return std::nullopt;
    return std::min(*left, *right);
  }

  std::string Describe() const override {
    return "video files " + left_->Name() + " + " + right_->Name();
  }

 private:
  ReadResult End(std::string reason) {
    ended_ = true;
    end_reason_ = std::move(reason);
    return {ReadStatus::kEnd, next_, end_reason_};
  }

  // Why a side with no frame `index` stopped, when it is not a plain end of
  // file: empty when the file declares no count or exactly index frames.
  std::string EarlyStop(const FrameGrabber& grabber, int64_t index) const {
    const std::optional<int64_t> count = grabber.FrameCount();
    if (!count || index >= *count) return {};
    return grabber.Name() + ": frame " + std::to_string(index) +
           " could not be read although the file declares " + std::to_string(*count) +
           " frames (truncated or undecodable)";
  }

  std::string EndReason(bool left_ok, bool right_ok, int64_t index) const {
    std::string reason;
    auto append = [&reason](const std::string& part) {
      if (part.empty()) return;
      if (!reason.empty()) reason += "; ";
      reason += part;
    };
    if (!left_ok) append(EarlyStop(*left_, index));
    if (!right_ok) append(EarlyStop(*right_, index));
    if (left_ok != right_ok) {
      const FrameGrabber& ended = left_ok ? *right_ : *left_;
      const FrameGrabber& other = left_ok ? *left_ : *right_;
      append(ended.Name() + " ended after " + std::to_string(index) + " frames while " +
             other.Name() + " has more");
    }
    return reason;
  }

  std::unique_ptr<FrameGrabber> left_, right_;
  SourceOptions options_;
  PairFinisher finisher_;
  int64_t left_start_ = 0, right_start_ = 0;
  int64_t next_ = 0;
  bool ended_ = false;
  std::string end_reason_;
};

}  // namespace

// ---------------------------------------------------------------------------
// cv::VideoCapture.

VideoCaptureGrabber::VideoCaptureGrabber(std::unique_ptr<cv::VideoCapture> capture,
                                         std::string name)
    : capture_(std::move(capture)), name_(std::move(name)) {
  if (!capture_ || !capture_->isOpened())
    throw std::invalid_argument("VideoCaptureGrabber: " + name_ + " is not opened");
}

VideoCaptureGrabber::~VideoCaptureGrabber() = default;

bool VideoCaptureGrabber::Grab() {
  try {
    return capture_->grab();
  } catch (const cv::Exception&) {
    // Some backends throw on device errors; to the source it is a failed grab.
    return false;
  }
}

bool VideoCaptureGrabber::Retrieve(cv::Mat& image) {
  try {
    return capture_->retrieve(image) && !image.empty();
  } catch (const cv::Exception&) {
    return false;
  }
}

std::optional<int64_t> VideoCaptureGrabber::Position() const {
  const double pos = capture_->get(cv::CAP_PROP_POS_FRAMES);
  if (!std::isfinite(pos) || pos < 0) return std::nullopt;
  return static_cast<int64_t>(std::llround(pos));
}

std::optional<int64_t> VideoCaptureGrabber::FrameCount() const {
  const double count = capture_->get(cv::CAP_PROP_FRAME_COUNT);
  if (!std::isfinite(count) || count <= 0) return std::nullopt;
  return static_cast<int64_t>(std::llround(count));
}

namespace {

// Opens capture with the first backend of `backends` that accepts target,
// in OpenCV's priority order as cv::CAP_ANY would, but never gPhoto2: it
// drives tethered still cameras, not video, and in OpenCV 4.6 probing it
// for a name or index it does not have enumerates USB for a third of a
// second and leaks that enumeration (found under LeakSanitizer). Returns
// whether one opened; tried lists the backends asked.
template <typename Target>
bool OpenWithBackends(cv::VideoCapture& capture, const Target& target,
                      const std::vector<cv::VideoCaptureAPIs>& backends, std::string& tried) {
  for (const cv::VideoCaptureAPIs backend : backends) {
    if (backend == cv::CAP_GPHOTO2) continue;
    tried += (tried.empty() ? "" : ", ") + cv::videoio_registry::getBackendName(backend);
    bool opened = false;
    try {
      opened = capture.open(target, backend);
    } catch (const cv::Exception&) {
      opened = false;  // this backend cannot; try the next
    }
    if (opened) return true;
  }
  return false;
}

}  // namespace

std::unique_ptr<FrameGrabber> OpenVideoFileGrabber(const std::string& path) {
  auto capture = std::make_unique<cv::VideoCapture>();
  std::string tried;
  if (!OpenWithBackends(*capture, path, cv::videoio_registry::getStreamBackends(), tried))
    throw std::runtime_error("video file '" + path +
                             "' cannot be opened (not a video, or no backend decodes it; tried " +
                             (tried.empty() ? std::string("none") : tried) + ")");
  return std::make_unique<VideoCaptureGrabber>(std::move(capture), path);
}

std::unique_ptr<FrameGrabber> OpenCameraGrabber(int camera_index, const SourceOptions& options) {
  source_internal::CheckOptionsOrThrow(options);
  if (camera_index < 0)
    throw std::invalid_argument("OpenCameraGrabber: negative camera index " +
                                std::to_string(camera_index));
  const std::string name = "cam:" + std::to_string(camera_index);
  auto capture = std::make_unique<cv::VideoCapture>();
  std::string tried;
  if (!OpenWithBackends(*capture, camera_index, cv::videoio_registry::getCameraBackends(), tried))
    throw std::runtime_error(name + ": camera cannot be opened (no such device, or busy; tried " +
                             (tried.empty() ? std::string("none: no camera support in OpenCV")
                                            : tried) +
                             ")");
  std::optional<cv::Size> size;
  if (options.camera_width)
    size = cv::Size(*options.camera_width, *options.camera_height);
  else if (options.expected_size)
    size = options.expected_size;
  // Requests a backend may refuse; set() returning false is not an error
  // (the size is verified below, timeouts by the camera source's clock).
  capture->set(cv::CAP_PROP_BUFFERSIZE, 1);
  capture->set(cv::CAP_PROP_READ_TIMEOUT_MSEC, options.grab_timeout_ms);
  if (size) {
    capture->set(cv::CAP_PROP_FRAME_WIDTH, size->width);
    capture->set(cv::CAP_PROP_FRAME_HEIGHT, size->height);
  }
  if (options.camera_fps) capture->set(cv::CAP_PROP_FPS, *options.camera_fps);
  if (size) {
    const cv::Size got(static_cast<int>(capture->get(cv::CAP_PROP_FRAME_WIDTH)),
                       static_cast<int>(capture->get(cv::CAP_PROP_FRAME_HEIGHT)));
    // Backends that cannot report the size answer 0; the per-frame size
    // check then decides.
    if (got.width > 0 && got.height > 0 && got != *size)
      throw std::runtime_error(name + ": asked for " + SizeString(*size) +
                               " but the camera delivers " + SizeString(got));
  }
  return std::make_unique<VideoCaptureGrabber>(std::move(capture), name);
}

std::unique_ptr<StereoSource> MakeCameraPairSource(std::unique_ptr<FrameGrabber> left,
                                                   std::unique_ptr<FrameGrabber> right,
                                                   const SourceOptions& options,
                                                   SteadyClockFn now, CameraReopen reopen) {
  source_internal::CheckOptionsOrThrow(options);
  CheckGrabbers(left, right, "MakeCameraPairSource");
  return std::make_unique<CameraPairSource>(std::move(left), std::move(right), options,
                                            std::move(now), std::move(reopen));
}

std::unique_ptr<StereoSource> MakeVideoPairSource(std::unique_ptr<FrameGrabber> left,
                                                  std::unique_ptr<FrameGrabber> right,
                                                  const SourceOptions& options) {
  source_internal::CheckOptionsOrThrow(options);
  CheckGrabbers(left, right, "MakeVideoPairSource");
  return std::make_unique<VideoPairSource>(std::move(left), std::move(right), options);
}

}  // namespace raven
