#include "raven/live/hud.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "raven/view/annotate.h"

namespace raven::live {
namespace {

constexpr int kStatusLineHeightPx = 20;
constexpr int kStatusLines = 3;
const cv::Scalar kRecognised(60, 220, 60), kUnlabelled(0, 230, 255), kRing(90, 90, 90),
    kText(230, 230, 230), kRig(255, 160, 60);

void Text(cv::Mat& img, const std::string& s, cv::Point at, double scale, const cv::Scalar& c) {
  cv::putText(img, s, at, cv::FONT_HERSHEY_SIMPLEX, scale, c, 1, cv::LINE_AA);
}

}  // namespace

std::string TopDownMapOptions::Check() const {
  if (!(max_range_m > 0 && max_range_m <= 10000)) return "max_range_m: must be in (0, 10000]";
  if (!(ring_step_m > 0 && ring_step_m <= max_range_m))
    return "ring_step_m: must be in (0, max_range_m]";
  if (!(hfov_deg >= 0 && hfov_deg < 180)) return "hfov_deg: must be in [0, 180)";
  return {};
}

std::string HudOptions::Check() const {
  if (min_image_width_px < 1 || min_image_width_px > 8192)
    return "min_image_width_px: must be in [1, 8192]";
  if (!(map_width_fraction > 0.1 && map_width_fraction <= 4))
    return "map_width_fraction: must be in (0.1, 4]";
  if (std::string e = map.Check(); !e.empty()) return "map." + e;
  return {};
}

void DrawTopDownMap(const std::vector<Detection>& objects, const TopDownMapOptions& options,
                    cv::Mat& panel) {
  if (const std::string e = options.Check(); !e.empty()) throw std::invalid_argument("DrawTopDownMap: " + e);
  if (panel.type() != CV_8UC3 || panel.cols < 40 || panel.rows < 40)
    throw std::invalid_argument("DrawTopDownMap: panel must be CV_8UC3 and at least 40x40");
  panel.setTo(cv::Scalar(25, 25, 25));
  const int margin = 14;
  // Metres to pixels: the farthest ring fits the height, half the width
  // fits the same scale (so rings are circles and angles are true).
  const double px_per_m =
      std::min((panel.rows - 2.0 * margin), (panel.cols / 2.0 - 4.0)) / options.max_range_m;
  const cv::Point2d rig(panel.cols / 2.0, panel.rows - margin);
  auto to_px = [&](double x_m, double z_m) {
    return cv::Point(static_cast<int>(std::lround(rig.x + x_m * px_per_m)),
                     static_cast<int>(std::lround(rig.y - z_m * px_per_m)));
  };
  for (double r = options.ring_step_m; r <= options.max_range_m + 1e-9; r += options.ring_step_m) {
    const int radius = static_cast<int>(std::lround(r * px_per_m));
    cv::ellipse(panel, cv::Point(static_cast<int>(rig.x), static_cast<int>(rig.y)),
                cv::Size(radius, radius), 0, 180, 360, kRing, 1, cv::LINE_AA);
    char label[16];
    std::snprintf(label, sizeof label, "%g", r);
    Text(panel, label, to_px(0, r) + cv::Point(2, -2), 0.35, kRing);
  }
  if (options.hfov_deg > 0) {
    // The view-angle model's edge rays (thesis eq. 3-10: x = z tan(α_max/2)).
    const double t = std::tan(options.hfov_deg * CV_PI / 360.0);
    const double z = options.max_range_m / std::sqrt(1 + t * t);
    cv::line(panel, to_px(0, 0), to_px(-t * z, z), kRing, 1, cv::LINE_AA);
    cv::line(panel, to_px(0, 0), to_px(t * z, z), kRing, 1, cv::LINE_AA);
  }
  cv::drawMarker(panel, to_px(0, 0), kRig, cv::MARKER_TRIANGLE_UP, 10, 2);
  // Label only the nearest few: the map is for the driver's glance (3.2),
  // and a label per object of a cluttered scene hides the rings.
  constexpr size_t kLabelled = 8;
  std::vector<double> ranges;
  for (const Detection& d : objects)
    if (d.position_m[2] > 0) ranges.push_back(d.position_m[2]);
  std::sort(ranges.begin(), ranges.end());
  const double label_limit = ranges.empty() ? 0 : ranges[std::min(ranges.size(), kLabelled) - 1];
  for (const Detection& d : objects) {
    const double x = d.position_m[0], z = d.position_m[2];
    if (!(z > 0) || !std::isfinite(x)) continue;
    const bool beyond = std::hypot(x, z) > options.max_range_m;
    const double k = beyond ? options.max_range_m / std::hypot(x, z) : 1.0;  // pinned to the edge
    const cv::Point at = to_px(x * k, z * k);
    const cv::Scalar colour = d.label ? kRecognised : kUnlabelled;
    // Width as a bar: the object's extent across the road, at least 3 px.
    const int half = std::max(2, static_cast<int>(std::lround(d.size_m[0] * px_per_m / 2)));
    cv::line(panel, at - cv::Point(half, 0), at + cv::Point(half, 0), colour, 3);
    if (z > label_limit) continue;
    char label[24];
    std::snprintf(label, sizeof label, beyond ? ">%.0f m" : "%.1f m", z);
    Text(panel, label, at + cv::Point(half + 3, 4), 0.35, colour);
  }
  Text(panel, "top view (m)", cv::Point(4, 12), 0.35, kText);
}

HudLayout DrawHud(const cv::Mat& right, const std::vector<Detection>& objects,
                  const HudStatus& status, const HudOptions& options, cv::Mat& out,
                  const std::vector<TruthObject>* truth) {
  if (const std::string e = options.Check(); !e.empty()) throw std::invalid_argument("DrawHud: " + e);
  if (right.empty() || right.type() != CV_8UC3)
    throw std::invalid_argument("DrawHud: right image must be non-empty CV_8UC3");
  AnnotateOptions annotate;
  annotate.min_output_width_px = options.min_image_width_px;
  annotate.draw_size = options.draw_size;
  static const std::vector<Detection> kNone;
  cv::Mat image;
  AnnotateObjects(right, options.draw_objects ? objects : kNone, annotate, image,
                  options.draw_truth ? truth : nullptr);

  HudLayout layout;
  layout.scale = AnnotationScale(right.cols, annotate);
  layout.image_rect = cv::Rect(0, 0, image.cols, image.rows);
  const int map_w =
      options.draw_map ? std::max(40, static_cast<int>(image.rows * options.map_width_fraction)) : 0;
  const int status_h = options.draw_status ? kStatusLines * kStatusLineHeightPx + 6 : 0;
  const cv::Size size(image.cols + map_w, std::max(image.rows, 40) + status_h);
  out.create(size, CV_8UC3);
  out.setTo(cv::Scalar(0, 0, 0));
  image.copyTo(out(layout.image_rect));
  if (options.draw_map) {
    layout.map_rect = cv::Rect(image.cols, 0, map_w, std::max(image.rows, 40));
    cv::Mat panel = out(layout.map_rect);
    DrawTopDownMap(objects, options.map, panel);
  }
  if (options.draw_status) {
    layout.status_rect = cv::Rect(0, size.height - status_h, size.width, status_h);
    cv::Mat strip = out(layout.status_rect);
    strip.setTo(cv::Scalar(40, 40, 40));
    char line[256];
    std::snprintf(line, sizeof line, "frame %lld   %.1f fps   latency %.1f ms   display %.1f ms%s%s",
                  static_cast<long long>(status.frame), status.fps, status.latency_ms,
                  status.end_to_end_ms, status.paused ? "   PAUSED" : "",
                  status.recording ? "   REC" : "");
    Text(strip, line, cv::Point(6, kStatusLineHeightPx - 4), 0.45, kText);
    const StageTimings& t = status.timings;
    std::snprintf(line, sizeof line,
                  "rectify %.1f  register %.1f  features %.1f  zoom %.1f  match %.1f  depth %.1f ms",
                  t.rectify_ms, t.registration_ms, t.features_ms, t.zoom_ms, t.correspondence_ms,
                  t.depth_ms);
    Text(strip, line, cv::Point(6, 2 * kStatusLineHeightPx - 4), 0.45, kText);
    std::snprintf(line, sizeof line, "%zu objects   dropped %lld   ", objects.size(),
                  static_cast<long long>(status.frames_dropped));
    Text(strip, line + status.source, cv::Point(6, 3 * kStatusLineHeightPx - 4), 0.45, kText);
    if (status.recording)
      cv::circle(strip, cv::Point(size.width - 12, 10), 5, cv::Scalar(0, 0, 255), cv::FILLED);
  }
  return layout;
}

}  // namespace raven::live
