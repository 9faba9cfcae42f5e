// Stereo sources: the first stage of the pipeline (thesis Figure 3.1, step 1,
// "a pair of stereo images is captured in computer memory"; capture
// discipline of section 3.3, Figure 3.3).
//
// One interface over three kinds of input:
//   - two image folders, or a sequence folder DIR/left + DIR/right
//     (CONTRACT.md "Stereo sequence folder"), paired by file name;
//   - two video files read in lock step;
//   - two cameras "cam:N" through cv::VideoCapture, grabbed left then right.
//
// The rule every source keeps: never mis-pair. A pair that cannot be formed
// (one side missing, undecodable, of another size than its partner or than
// the rig, a camera grab that timed out) is reported as ReadStatus::kSkipped
// with its index and a reason that names the file(s) or camera, and the
// stream goes on with the next pair. Expected per-frame outcomes are values;
// exceptions are only for broken preconditions (std::invalid_argument) and
// for failing to open a source (std::runtime_error, one line naming the path
// or camera).
//
// Details per kind: image_folder_source.h (pairing, header checks, format
// conversion), frame_grabber.h (video lock step, the camera capture
// discipline, and the FrameGrabber seam the tests drive with fakes).
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

namespace raven {

// One stereo pair in memory. A StereoSource writes into the caller's frame
// and reuses its buffers: once the image size is stable, Read() allocates no
// pixel memory, and the next Read() overwrites the pixels in place, so
// clone() what must outlive it. Contents are only meaningful after
// ReadStatus::kOk.
struct StereoFrame {
  int64_t index = -1;  // pair index in the stream (see each source for its meaning)
  cv::Mat left, right;  // CV_8UC3, BGR (OpenCV order), same size
  // Supplementary grayscale images (thesis 3.3: "the left image is averaged
  // across its color planes"): CV_8UC1, (B + G + R) / 3 rounded to nearest;
  // see raven/core/supplementary_gray.h.
  cv::Mat left_gray, right_gray;
  // Where the images came from: the file name ("000012.png") for folders,
  // "FILE#FRAME" for video files ("left.avi#12"), "cam:N#GRAB" for cameras
  // ("cam:0#12", GRAB counting every successful grab of that camera, so gaps
  // show discarded frames).
  std::string left_name, right_name;
};

enum class ReadStatus {
  kOk,       // frame holds a valid pair
  kSkipped,  // this index has no valid pair (reason says why); keep reading
  kEnd,      // no more pairs; every further Read() returns kEnd again
};

const char* ToString(ReadStatus status);

struct ReadResult {
  ReadStatus status = ReadStatus::kEnd;
  int64_t index = -1;  // the pair index this result is about (kEnd: the next index)
  // kSkipped: names the file(s) or camera and what was wrong
  // ("right/000007.png: truncated or corrupt PNG (decoder failed)").
  // kEnd: empty for a normal end; otherwise why the stream stopped early
  // ("right.avi ended after 12 frames while left.avi has more").
  std::string reason;
};

// Counters over the life of a source.
struct SourceStats {
  int64_t frames_read = 0;     // Read() results with kOk
  int64_t frames_skipped = 0;  // Read() results with kSkipped
  int64_t grab_retries = 0;    // cameras: grab attempts after the first for a pair (3.3)
  int64_t left_discarded = 0;  // cameras: good left grabs thrown away because right failed
  int64_t reopen_attempts = 0; // cameras: attempts to open a lost camera again
  int64_t reopens = 0;         // cameras: of those, the ones that opened it
};

struct SourceOptions {
  // A camera grab that fails or takes longer than this is retried: the
  // thesis's capture board timed out after 100 ms (3.3). Must exceed the
  // camera's frame period (33 ms at 30 fps), milliseconds.
  int grab_timeout_ms = 100;
  // Extra grab attempts for one camera pair after a failed or late grab;
  // 3 bounds the worst-case Read() at (1 + 3) x 2 x grab_timeout_ms while
  // riding out the occasional acquisition error the thesis describes (3.3).
  int max_grab_retries = 3;
  // Live sources: after this many skipped pairs in a row the camera is taken
  // as lost and the stream ends (kEnd with a reason) instead of skipping
  // forever. 30 is about one second of video.
  int max_consecutive_skips = 30;
  // Cameras: after this many failed grabs of one camera in a row (Grab()
  // false: the device delivered nothing; a late frame is not a failure) it
  // is taken as disconnected: released at once and opened again (same
  // index, same requested size and rate), reported as "cam:N lost,
  // reopening (attempt K)" and, once a pair is formed again, "cam:N back".
  // The thesis's "successive attempts ... to recapture" (3.3) carried one
  // level up, to the device. 8 is two pairs' worth of attempts at the
  // default max_grab_retries, so a single bad pair never triggers it, and a
  // camera whose grabs fail at the 100 ms timeout is released after 0.8 s.
  // The pairs skipped meanwhile count towards max_consecutive_skips as
  // before. 0: never reopen.
  int reopen_after_failed_grabs = 8;
  // Cameras: the first reopen attempt is made at once; after each failed
  // one the next waits this long, doubled per attempt up to
  // reopen_backoff_max_ms, milliseconds. A camera that re-enumerates after a
  // USB glitch is back within a few hundred milliseconds; backing off keeps
  // a dead one from being probed in a tight loop (each open probes the
  // backends).
  int reopen_backoff_ms = 250;
  // The longest wait between reopen attempts, milliseconds. It bounds how
  // long one Read() blocks while a camera is lost, so how long a stopped
  // run waits for its capture thread, and finds a camera that returns
  // within about a second of its return.
  int reopen_backoff_max_ms = 1000;
  // Image files whose header declares a side longer than this are refused
  // before decoding (a crafted header must not make us allocate gigabytes),
  // pixels. 16384 is well above any camera the pipeline is meant for.
  int max_image_side = 16384;
  // Same, for width x height: 64 Mi pixels (2^26), i.e. 192 MiB as BGR.
  int64_t max_image_pixels = int64_t{1} << 26;
  // Image files larger than this are refused before being read, bytes.
  // 1 GiB is far above a 64 Mpx PNG of real content.
  int64_t max_file_bytes = int64_t{1} << 30;
  // When set (from the rig's image_width / image_height), a pair of another
  // size is skipped with a reason instead of reaching the pipeline.
  std::optional<cv::Size> expected_size;
  // Cameras: capture size to ask for, pixels, both or neither. When unset and
  // expected_size is set, the camera is asked for expected_size. Opening
  // fails when the camera does not deliver the size asked for.
  std::optional<int> camera_width, camera_height;
  // Cameras: frame rate to ask for, frames per second; its period must be
  // shorter than grab_timeout_ms.
  std::optional<double> camera_fps;

  // Empty when usable; otherwise a message naming the bad field
  // ("grab_timeout_ms: must be in [1, 60000], got 0").
  std::string Check() const;
};

// The stream of stereo pairs. Not thread-safe; one reader at a time.
class StereoSource {
 public:
  virtual ~StereoSource() = default;

  // Reads the next pair into frame (reusing its buffers). Never throws for
  // per-frame problems: those are kSkipped results. After kEnd, returns kEnd.
  virtual ReadResult Read(StereoFrame& frame) = 0;

  // Number of pair indices the stream will report (folders: exact; video
  // files: from the container, the shorter of the two; cameras: nullopt).
  virtual std::optional<int64_t> FrameCount() const { return std::nullopt; }

  // One line for people ("image folders a/ + b/ (120 names)").
  virtual std::string Describe() const = 0;

  // True for cameras: frames are not repeatable and may be dropped.
  virtual bool IsLive() const { return false; }

  const SourceStats& Stats() const { return stats_; }

  // Events of the stream that are no pair's outcome but that people should
  // hear about ("cam:1 lost, reopening (attempt 2)", "cam:1 back"), oldest
  // first, gathered since the last call; the runner passes them to its
  // warning callback after every Read(). Same thread as Read(). Allocates
  // nothing when there are none.
  std::vector<std::string> TakeNotices() { return std::exchange(notices_, {}); }

 protected:
  SourceStats stats_;
  std::vector<std::string> notices_;
};

// Parses a camera spec strictly: "cam:N" with N a non-negative decimal
// integer (digits only, fits an int). Returns nullopt when spec does not
// start with "cam:" (it is then a path); throws std::invalid_argument naming
// the spec when it starts with "cam:" but N is malformed ("cam:x", "cam:-1",
// "cam: 1", "cam:").
std::optional<int> ParseCameraSpec(const std::string& spec);

// Opens a stereo source from two specs, each an image folder, a video file
// or "cam:N"; both must be of the same kind. Throws std::invalid_argument
// for bad options, mixed kinds, a malformed cam spec or the same camera
// twice; std::runtime_error (one line naming the path or camera) when a
// folder or file does not exist, a folder holds no images, or a video file
// or camera cannot be opened.
std::unique_ptr<StereoSource> OpenStereoSource(const std::string& left_spec,
                                               const std::string& right_spec,
                                               const SourceOptions& options);

// Opens the CONTRACT's sequence folder: DIR/left/*.png and DIR/right/*.png
// (JPEG accepted), paired by file name. DIR/rig.yml is the caller's to read
// (raven::ReadRigFile); pass its image size as options.expected_size. Throws
// std::runtime_error naming DIR, DIR/left or DIR/right when missing or empty.
std::unique_ptr<StereoSource> OpenSequenceFolder(const std::string& dir,
                                                 const SourceOptions& options);

}  // namespace raven
