#include "raven/live/live_display.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>

#include <opencv2/highgui.hpp>
#include <opencv2/imgproc.hpp>

#include "raven/io/atomic_file.h"

namespace raven::live {
namespace {

bool HaveDisplay() {
  const char* x = std::getenv("DISPLAY");
  const char* wayland = std::getenv("WAYLAND_DISPLAY");
  return (x != nullptr && *x != '\0') || (wayland != nullptr && *wayland != '\0');
}

constexpr int kEsc = 27;


}  // namespace

std::string LiveDisplayOptions::Check() const {
  if (window_name.empty()) return "window_name: must not be empty";
  if (calibration_estimate_every < 1) return "calibration_estimate_every: must be >= 1";
  if (std::string e = hud.Check(); !e.empty()) return "hud." + e;
  if (std::string e = calibration.Check(); !e.empty()) return "calibration." + e;
  if (std::string e = registration.Check(); !e.empty()) return "registration." + e;
  return {};
}

std::string LiveDisplay::KeyHelp() {
  return "Keys in the --show window: space pause/resume | n step one frame (paused) | "
         "o object windows | m top-down map | i status strip | t truth boxes | "
         "c calibration view (red cross-hairs, live shift/roll) | s save snapshot "
         "(raven-snapshot-FRAME.png) | q or Esc quit (the run ends cleanly)";
}

LiveDisplay::LiveDisplay(const LiveDisplayOptions& options) : options_(options) {
  if (const std::string e = options.Check(); !e.empty())
    throw std::invalid_argument("LiveDisplay: " + e);
  paused_ = options.start_paused;
  calibration_mode_ = options.calibration_mode;
  if (!options.headless) {
    if (!HaveDisplay())
      throw std::runtime_error("--show: no display (DISPLAY is not set); on a headless machine run "
                               "under xvfb-run");
    cv::namedWindow(options.window_name, cv::WINDOW_AUTOSIZE);
    open_ = true;
  }
}

LiveDisplay::~LiveDisplay() {
  try {
    Close();
  } catch (...) {
    // A destructor must not throw; Close() called explicitly reports errors.
  }
}

void LiveDisplay::Close() {
  if (closed_) return;
  closed_ = true;
  if (open_) {
    cv::destroyWindow(options_.window_name);
    cv::waitKey(1);  // let the backend process the destruction
    open_ = false;
  }
  if (!options_.final_snapshot_path.empty() && !canvas_.empty())
    WriteImageAtomically(options_.final_snapshot_path, canvas_);
}

bool LiveDisplay::HandleKey(int key) {
  if (key < 0) return true;
  switch (key & 0xFF) {
    case 'q': case 'Q': case kEsc: return false;
    case ' ': case 'p': paused_ = !paused_; break;
    case 'n': case '.': step_ = true; break;
    case 'o': options_.hud.draw_objects = !options_.hud.draw_objects; break;
    case 'm': options_.hud.draw_map = !options_.hud.draw_map; break;
    case 'i': options_.hud.draw_status = !options_.hud.draw_status; break;
    case 't': options_.hud.draw_truth = !options_.hud.draw_truth; break;
    case 'c': calibration_mode_ = !calibration_mode_; break;
    case 's': SaveSnapshot(); break;
    default: break;
  }
  return true;
}

bool LiveDisplay::WindowClosed() const {
  // A window the user closed reports -1 for every property (GTK, Qt); the
  // autosize property is one every backend answers while the window exists.
  return open_ && cv::getWindowProperty(options_.window_name, cv::WND_PROP_AUTOSIZE) < 0;
}

void LiveDisplay::SaveSnapshot() {
  if (canvas_.empty()) return;
  char name[48];
  std::snprintf(name, sizeof name, "raven-snapshot-%06lld.png", static_cast<long long>(last_frame_));
  WriteImageAtomically(std::filesystem::path(options_.snapshot_dir) / name, canvas_);
}

void LiveDisplay::Draw(const DisplayInput& input) {
  HudStatus status = input.status;
  status.fps = fps_;
  status.paused = paused_;
  if (calibration_mode_) {
    if (input.left == nullptr || input.right == nullptr)
      throw std::invalid_argument("LiveDisplay::Show: calibration mode needs the raw left and right");
    if (frames_shown_ % options_.calibration_estimate_every == 0 || !readout_.valid)
      readout_ = MakeCalibrationReadout(
          EstimateRegistration(*input.left, *input.right, options_.registration, workspace_),
          input.left->cols);
    DrawCalibrationView(*input.left, *input.right, readout_, options_.calibration, canvas_);
    layout_ = HudLayout{};
  } else {
    const cv::Mat* image = input.matched_right ? input.matched_right : input.right;
    if (image == nullptr) throw std::invalid_argument("LiveDisplay::Show: no image");
    static const std::vector<Detection> kNone;
    layout_ = DrawHud(*image, input.objects ? *input.objects : kNone, status, options_.hud, hud_,
                      input.truth);
    if (input.side_view != nullptr && !input.side_view->empty() &&
        input.side_view->type() == CV_8UC3) {
      // Side panel at the image part's height, nearest-neighbour like the image.
      const int h = layout_.image_rect.height;
      const int w = std::max(1, input.side_view->cols * h / std::max(1, input.side_view->rows));
      canvas_.create(hud_.rows, hud_.cols + w, CV_8UC3);
      canvas_.setTo(cv::Scalar(0, 0, 0));
      hud_.copyTo(canvas_(cv::Rect(0, 0, hud_.cols, hud_.rows)));
      cv::Mat panel = canvas_(cv::Rect(hud_.cols, 0, w, h));
      cv::resize(*input.side_view, panel, panel.size(), 0, 0, cv::INTER_NEAREST);
      if (!input.side_view_title.empty())
        cv::putText(panel, input.side_view_title, cv::Point(6, 18), cv::FONT_HERSHEY_SIMPLEX, 0.5,
                    cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
    } else {
      hud_.copyTo(canvas_);
    }
  }
}

bool LiveDisplay::Show(const DisplayInput& input) {
  const auto now = std::chrono::steady_clock::now();
  if (frames_shown_ > 0) {
    const double dt = std::chrono::duration<double>(now - last_show_).count();
    // Smoothed over about ten frames: readable, yet follows a change in a second.
    if (dt > 0) fps_ = fps_ == 0 ? 1.0 / dt : 0.9 * fps_ + 0.1 / dt;
  }
  last_show_ = now;
  last_frame_ = input.status.frame;
  Draw(input);
  ++frames_shown_;
  if (!open_) return true;
  cv::imshow(options_.window_name, canvas_);
  if (!HandleKey(cv::waitKey(1))) return false;
  step_ = false;
  while (paused_ && !step_ && !(options_.stop != nullptr && options_.stop->load())) {
    Draw(input);  // shows PAUSED and any toggled overlay
    cv::imshow(options_.window_name, canvas_);
    if (!HandleKey(cv::waitKey(30))) return false;
    if (WindowClosed()) return false;
  }
  step_ = false;
  return !WindowClosed();
}

}  // namespace raven::live
