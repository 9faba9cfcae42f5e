// Frame grabbers: one image stream (a camera or a video file) behind the
// two calls the capture discipline of thesis 3.3 needs, and the stereo
// sources built over two of them.
//
// The split between Grab() and Retrieve() is cv::VideoCapture's: grab()
// latches the next frame (the exposure), retrieve() decodes it. Grabbing
// left and then right before retrieving either keeps the two exposures as
// close in time as the API allows; the thesis's Figure 3.3 likewise
// captures the right image while the left one is still being processed.
//
// Tests drive the stereo sources with fake grabbers (timeouts, failures,
// size changes) and a fake clock, so no hardware is needed.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include <opencv2/core.hpp>

#include "raven/source/stereo_source.h"

namespace cv {
class VideoCapture;
}

namespace raven {

class FrameGrabber {
 public:
  virtual ~FrameGrabber() = default;

  // Latches the next frame; false when none could be had (end of file,
  // device error, backend timeout). May block.
  virtual bool Grab() = 0;

  // Decodes the frame latched by the last successful Grab() into image
  // (reusing its buffer). Any type cv::VideoCapture delivers is accepted
  // (the sources convert to CV_8UC3). False when decoding failed.
  virtual bool Retrieve(cv::Mat& image) = 0;

  // Frames consumed so far, as the backend counts them (CAP_PROP_POS_FRAMES)
  // when it knows; used to check that two files stay in lock step.
  virtual std::optional<int64_t> Position() const { return std::nullopt; }

  // Total frames when known (video files: from the container).
  virtual std::optional<int64_t> FrameCount() const { return std::nullopt; }

  // What to call it in messages and frame names: "cam:0", "data/left.avi".
  virtual std::string Name() const = 0;
};

// cv::VideoCapture behind FrameGrabber.
class VideoCaptureGrabber : public FrameGrabber {
 public:
  // Takes an opened capture (throws std::invalid_argument when null or not
  // opened).
  VideoCaptureGrabber(std::unique_ptr<cv::VideoCapture> capture, std::string name);
  ~VideoCaptureGrabber() override;

  bool Grab() override;
  bool Retrieve(cv::Mat& image) override;
  std::optional<int64_t> Position() const override;
  std::optional<int64_t> FrameCount() const override;
  std::string Name() const override { return name_; }

 private:
  std::unique_ptr<cv::VideoCapture> capture_;
  std::string name_;
};

// Opens a video file with cv::VideoCapture. Throws std::runtime_error naming
// the path when it cannot be opened.
std::unique_ptr<FrameGrabber> OpenVideoFileGrabber(const std::string& path);

// Opens camera index N (spec "cam:N") with cv::VideoCapture: the camera
// backends in OpenCV's priority order, as cv::CAP_ANY, except gPhoto2 (for
// tethered still cameras). Asks for the capture size and rate in options
// (see SourceOptions); sets a one-frame buffer where the backend allows (a
// deeper queue hands out old frames, which could pair a stale left with a
// fresh right) and the backend read timeout where supported (OpenCV 4.6
// honours CAP_PROP_READ_TIMEOUT_MSEC only in FFmpeg; the V4L2 backend waits
// up to its own select() timeout, so the steady_clock check in the camera
// source is what enforces grab_timeout_ms). No open timeout is passed:
// OpenCV 4.6 backends that do not consume an open() parameter refuse to
// open. Throws std::runtime_error naming "cam:N" when the camera cannot be
// opened or does not deliver the size asked for.
std::unique_ptr<FrameGrabber> OpenCameraGrabber(int camera_index, const SourceOptions& options);

// The clock the camera source times grabs with; tests pass a fake.
using SteadyClockFn = std::function<std::chrono::steady_clock::time_point()>;

// Opens one camera again after it was lost: returns the new grabber, or
// throws (a std::exception whose what() says why, as OpenCameraGrabber's
// std::runtime_error does). A null return counts as a failed attempt.
using FrameGrabberFactory = std::function<std::unique_ptr<FrameGrabber>()>;

// How the camera source waits between reopen attempts; tests pass a fake
// that advances their fake clock.
using SleepFn = std::function<void(std::chrono::steady_clock::duration)>;

// Reopening lost cameras (SourceOptions::reopen_after_failed_grabs). The
// factories are called on the thread that calls Read().
struct CameraReopen {
  FrameGrabberFactory left, right;  // empty: that camera is never reopened
  SleepFn sleep;                    // empty: std::this_thread::sleep_for
};

// Two cameras under the capture discipline of thesis 3.3 (Figure 3.3):
//   1. grab left; a grab that fails or takes longer than grab_timeout_ms is
//      retried (the thesis's board "times out after 100 ms, then successive
//      attempts are made to recapture");
//   2. after a good left grab, grab right; if that fails or is late, the
//      left frame is discarded too (pairing it with a later right frame
//      would pair two different instants) and the pair is attempted again
//      from the left;
//   3. retrieve left, then right, convert to CV_8UC3, check sizes and form
//      the supplementary grayscale images.
// At most 1 + max_grab_retries attempts per pair; when all fail the index
// is reported kSkipped with the last failure as the reason. After
// max_consecutive_skips skipped pairs in a row the stream ends (kEnd, with
// a reason): the camera is taken as lost. Index = pair attempts so far.
//
// Disconnects: a camera that fails reopen_after_failed_grabs grabs in a row
// (and has a factory in `reopen`) is released at once, so the device is
// free, and the pair is skipped. The next Read() opens it again through the
// factory (attempt 1, immediately); a failed attempt skips that pair too,
// and each later Read() first waits out the backoff (reopen_backoff_ms,
// doubling, at most reopen_backoff_max_ms) and tries again. A reopened
// camera that goes on failing is released again after as many failed grabs.
// Every attempt is a notice ("cam:1 lost, reopening (attempt 2)"), and so is
// the first pair formed after it ("cam:1 back (...)"): TakeNotices(). The
// frame names go on counting grabs across a reopen.
// Throws std::invalid_argument for null grabbers or bad options.
std::unique_ptr<StereoSource> MakeCameraPairSource(std::unique_ptr<FrameGrabber> left,
                                                   std::unique_ptr<FrameGrabber> right,
                                                   const SourceOptions& options,
                                                   SteadyClockFn now = {},
                                                   CameraReopen reopen = {});

// Two video files read in lock step: grab both, check their positions
// agree, retrieve both. The end of either ends the stream (kEnd; the reason
// says which file ended early when the other still had frames, or when a
// file stopped before the frame count its container declares, which is
// how a frame that cannot be decoded mid-stream shows). A frame that was
// grabbed but cannot be decoded leaves both files in step and is skipped; a
// lost lock step (positions disagree) ends the stream with a reason. Pairs
// of different sizes are skipped. Index = frame number in both files.
std::unique_ptr<StereoSource> MakeVideoPairSource(std::unique_ptr<FrameGrabber> left,
                                                  std::unique_ptr<FrameGrabber> right,
                                                  const SourceOptions& options);

}  // namespace raven
