// The live window of `raven run --show` and `raven view` (OpenCV highgui):
// the heads-up display (hud.h) or, in calibration mode, the two images with
// the red cross-hairs and the live registration readout
// (calibration_view.h); keys to pause, step, toggle overlays, save a
// snapshot and quit (KeyHelp()). One object per window; every call from the
// same thread (highgui's rule).
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "raven/io/records.h"
#include "raven/live/calibration_view.h"
#include "raven/live/hud.h"
#include "raven/preprocess/registration.h"

namespace raven::live {

struct LiveDisplayOptions {
  std::string window_name = "raven";  // highgui window title
  HudOptions hud;
  CalibrationViewOptions calibration;
  bool calibration_mode = false;      // start in calibration mode (key 'c' toggles)
  // Calibration mode: re-estimate the registration on one displayed frame in
  // this many (an estimate costs ~10 ms at 640x480; the readout only needs a
  // few updates a second).
  int calibration_estimate_every = 1;
  RegistrationOptions registration;   // for the calibration readout
  std::string snapshot_dir = ".";     // where key 's' saves raven-snapshot-FRAME.png
  // When set, the last image shown is written here (PNG) by Close(): what
  // the window showed at the end, for scripts and the Xvfb test.
  std::string final_snapshot_path;
  bool start_paused = false;          // wait for a key before the first frame advances
  // Draw only, never open a window (tests and the benchmark's display stage).
  bool headless = false;
  // When non-null and set (the run's SIGINT/SIGTERM flag), a paused display
  // stops waiting for keys, so that Ctrl-C works while paused.
  const std::atomic<bool>* stop = nullptr;
  std::string Check() const;
};

// One frame to show. The images are only read during Show().
struct DisplayInput {
  const cv::Mat* left = nullptr;           // raw left (calibration mode), CV_8UC3
  const cv::Mat* right = nullptr;          // raw right (calibration mode), CV_8UC3
  const cv::Mat* matched_right = nullptr;  // the image the boxes are in (HUD), CV_8UC3
  const std::vector<Detection>* objects = nullptr;  // may be null: none
  const std::vector<TruthObject>* truth = nullptr;  // may be null
  // An extra BGR panel shown to the right of the HUD, scaled to the image
  // part's height (the dense depth view of raven run --dense); may be null.
  const cv::Mat* side_view = nullptr;
  std::string side_view_title;             // drawn over the panel
  HudStatus status;                        // fps is filled in by the display
};

class LiveDisplay {
 public:
  // Opens the window (unless headless). Throws std::runtime_error when no
  // display is available (DISPLAY / WAYLAND_DISPLAY unset: "run under
  // xvfb-run on a headless machine"), std::invalid_argument for bad options.
  explicit LiveDisplay(const LiveDisplayOptions& options);
  ~LiveDisplay();
  LiveDisplay(const LiveDisplay&) = delete;
  LiveDisplay& operator=(const LiveDisplay&) = delete;

  // Draws and shows one frame and handles the keys; while paused it keeps
  // the window alive until a key resumes, steps or quits. Returns false when
  // the user quit (q / Esc / window closed).
  bool Show(const DisplayInput& input);

  // Writes final_snapshot_path (if set) and closes the window. Idempotent;
  // throws std::runtime_error when the snapshot cannot be written.
  void Close();

  const cv::Mat& last_image() const { return canvas_; }
  const HudLayout& last_layout() const { return layout_; }
  const CalibrationReadout& last_readout() const { return readout_; }
  int64_t frames_shown() const { return frames_shown_; }
  bool paused() const { return paused_; }
  bool calibration_mode() const { return calibration_mode_; }

  // Handles one key code as the window would (tests; also used internally).
  // Returns false for quit.
  bool HandleKey(int key);

  // The key list, for --help.
  static std::string KeyHelp();

 private:
  void Draw(const DisplayInput& input);
  void SaveSnapshot();
  bool WindowClosed() const;

  LiveDisplayOptions options_;
  bool open_ = false, closed_ = false;
  bool paused_ = false, step_ = false, calibration_mode_ = false;
  cv::Mat canvas_, hud_;
  HudLayout layout_;
  CalibrationReadout readout_;
  RegistrationWorkspace workspace_;
  int64_t frames_shown_ = 0, last_frame_ = -1;
  double fps_ = 0;
  std::chrono::steady_clock::time_point last_show_{};
};

}  // namespace raven::live
