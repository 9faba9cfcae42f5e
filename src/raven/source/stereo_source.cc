#include "raven/source/stereo_source.h"

#include <charconv>
#include <cmath>
#include <filesystem>
#include <stdexcept>
#include <string_view>
#include <system_error>

#include "raven/source/frame_grabber.h"
#include "raven/source/image_folder_source.h"
#include "raven/source/source_internal.h"

namespace raven {
namespace {

namespace fs = std::filesystem;

std::string RangeError(const char* field, int64_t lo, int64_t hi, int64_t got) {
  return std::string(field) + ": must be in [" + std::to_string(lo) + ", " + std::to_string(hi) +
         "], got " + std::to_string(got);
}

enum class SpecKind { kCamera, kFolder, kVideo };

const char* KindName(SpecKind kind) {
  switch (kind) {
    case SpecKind::kCamera: return "a camera";
    case SpecKind::kFolder: return "an image folder";
    case SpecKind::kVideo: return "a video file";
  }
  return "?";
}

struct Spec {
  SpecKind kind = SpecKind::kVideo;
  int camera = -1;
};

Spec ClassifySpec(const std::string& spec, const char* side) {
  if (spec.empty()) throw std::invalid_argument(std::string(side) + " source: empty spec");
  if (const std::optional<int> camera = ParseCameraSpec(spec)) return {SpecKind::kCamera, *camera};
  std::error_code ec;
  const fs::file_status status = fs::status(spec, ec);
  if (ec || !fs::exists(status))
    throw std::runtime_error(std::string(side) + " source '" + spec +
                             "': no such file or folder (expected an image folder, a video "
                             "file or cam:N)");
  // Anything else that exists (a regular file, a device node) is for
  // cv::VideoCapture to open.
  return {fs::is_directory(status) ? SpecKind::kFolder : SpecKind::kVideo, -1};
}

}  // namespace

const char* ToString(ReadStatus status) {
  switch (status) {
    case ReadStatus::kOk: return "ok";
    case ReadStatus::kSkipped: return "skipped";
    case ReadStatus::kEnd: return "end";
  }
  return "?";
}

std::string SourceOptions::Check() const {
  if (grab_timeout_ms < 1 || grab_timeout_ms > 60000)
    return RangeError("grab_timeout_ms", 1, 60000, grab_timeout_ms);
  if (max_grab_retries < 0 || max_grab_retries > 100)
    return RangeError("max_grab_retries", 0, 100, max_grab_retries);
  if (max_consecutive_skips < 1 || max_consecutive_skips > 1000000)
    return RangeError("max_consecutive_skips", 1, 1000000, max_consecutive_skips);
  if (reopen_after_failed_grabs < 0 || reopen_after_failed_grabs > 1000000)
    return RangeError("reopen_after_failed_grabs", 0, 1000000, reopen_after_failed_grabs);
  if (reopen_backoff_ms < 1 || reopen_backoff_ms > 60000)
    return RangeError("reopen_backoff_ms", 1, 60000, reopen_backoff_ms);
  if (reopen_backoff_max_ms < reopen_backoff_ms || reopen_backoff_max_ms > 60000)
    return RangeError("reopen_backoff_max_ms", reopen_backoff_ms, 60000, reopen_backoff_max_ms);
  // OpenCV's own decoder limits (CV_IO_MAX_IMAGE_WIDTH/HEIGHT 2^20,
  // CV_IO_MAX_IMAGE_PIXELS 2^30) bound ours.
  if (max_image_side < 1 || max_image_side > (1 << 20))
    return RangeError("max_image_side", 1, 1 << 20, max_image_side);
  if (max_image_pixels < 1 || max_image_pixels > (int64_t{1} << 30))
    return RangeError("max_image_pixels", 1, int64_t{1} << 30, max_image_pixels);
  // A file is handed to cv::imdecode as one cv::Mat row: int-sized.
  if (max_file_bytes < 1 || max_file_bytes > 0x7FFFFFFF)
    return RangeError("max_file_bytes", 1, 0x7FFFFFFF, max_file_bytes);
  if (expected_size) {
    if (expected_size->width < 1 || expected_size->width > max_image_side)
      return RangeError("expected_size.width", 1, max_image_side, expected_size->width);
    if (expected_size->height < 1 || expected_size->height > max_image_side)
      return RangeError("expected_size.height", 1, max_image_side, expected_size->height);
  }
  if (camera_width.has_value() != camera_height.has_value())
    return "camera_width, camera_height: give both or neither";
  if (camera_width) {
    if (*camera_width < 1 || *camera_width > max_image_side)
      return RangeError("camera_width", 1, max_image_side, *camera_width);
    if (*camera_height < 1 || *camera_height > max_image_side)
      return RangeError("camera_height", 1, max_image_side, *camera_height);
  }
  if (camera_fps) {
    if (!std::isfinite(*camera_fps) || !(*camera_fps > 0) || *camera_fps > 1000)
      return "camera_fps: must be in (0, 1000], got " + std::to_string(*camera_fps);
    // Every grab waits up to one frame period for the next exposure; a
    // period at or over the timeout would make every grab "time out".
    const double period_ms = 1000.0 / *camera_fps;
    if (!(period_ms < grab_timeout_ms))
      return "camera_fps: frame period " + std::to_string(period_ms) +
             " ms must be shorter than grab_timeout_ms " + std::to_string(grab_timeout_ms);
  }
  return {};
}

std::optional<int> ParseCameraSpec(const std::string& spec) {
  static constexpr std::string_view kPrefix = "cam:";
  if (spec.compare(0, kPrefix.size(), kPrefix) != 0) return std::nullopt;
  const std::string_view digits = std::string_view(spec).substr(kPrefix.size());
  int index = -1;
  bool ok = !digits.empty() && digits.size() <= 9;  // 9 digits always fit an int
  for (char c : digits) ok = ok && c >= '0' && c <= '9';
  if (ok) {
    const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), index);
    ok = ec == std::errc() && end == digits.data() + digits.size();
  }
  if (!ok)
    throw std::invalid_argument("camera spec '" + spec +
                                "': expected cam:N with N a non-negative integer (cam:0, cam:1)");
  return index;
}

std::unique_ptr<StereoSource> OpenStereoSource(const std::string& left_spec,
                                               const std::string& right_spec,
                                               const SourceOptions& options) {
  source_internal::CheckOptionsOrThrow(options);
  const Spec left = ClassifySpec(left_spec, "left");
  const Spec right = ClassifySpec(right_spec, "right");
  if (left.kind != right.kind)
    throw std::invalid_argument("left source '" + left_spec + "' is " + KindName(left.kind) +
                                " but right source '" + right_spec + "' is " +
                                KindName(right.kind) + "; both must be of the same kind");
  switch (left.kind) {
    case SpecKind::kCamera: {
      if (left.camera == right.camera)
        throw std::invalid_argument("left and right are the same camera " + left_spec);
      // Opened left first; if the right camera fails, the left one is
      // released by its unique_ptr before the exception leaves.
      auto left_grabber = OpenCameraGrabber(left.camera, options);
      auto right_grabber = OpenCameraGrabber(right.camera, options);
      // A lost camera is opened again the way it was opened first.
      CameraReopen reopen;
      reopen.left = [index = left.camera, options] { return OpenCameraGrabber(index, options); };
      reopen.right = [index = right.camera, options] { return OpenCameraGrabber(index, options); };
      return MakeCameraPairSource(std::move(left_grabber), std::move(right_grabber), options, {},
                                  std::move(reopen));
    }
    case SpecKind::kFolder:
      return OpenImageFolderPair(left_spec, right_spec, options);
    case SpecKind::kVideo: {
      auto left_grabber = OpenVideoFileGrabber(left_spec);
      auto right_grabber = OpenVideoFileGrabber(right_spec);
      return MakeVideoPairSource(std::move(left_grabber), std::move(right_grabber), options);
    }
  }
  throw std::logic_error("OpenStereoSource: unhandled source kind");
}

std::unique_ptr<StereoSource> OpenSequenceFolder(const std::string& dir,
                                                 const SourceOptions& options) {
  source_internal::CheckOptionsOrThrow(options);
  std::error_code ec;
  if (!fs::is_directory(dir, ec))
    throw std::runtime_error("sequence folder '" + dir + "' " +
                             (fs::exists(dir, ec) ? "is not a folder" : "does not exist"));
  const fs::path root(dir);
  return OpenImageFolderPair((root / "left").string(), (root / "right").string(), options,
                             "sequence folder " + dir);
}

}  // namespace raven
