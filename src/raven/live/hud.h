// The heads-up display of the live run (thesis 3.2: "all objects in the
// cameras' field of view are graphically represented to the user in real
// time"): the right image with the object windows, their range, size and
// label; a top-down map of the objects ahead with range rings; and a status
// strip with the frame rate, per-stage timings and dropped frames.
//
// Layout of the output image (HudLayout says where each part went):
//   +----------------------------+-----------+
//   | right image x scale        | top-down  |
//   | (boxes at bbox x scale)    | map       |
//   +----------------------------+-----------+
//   | status strip (3 text lines)            |
//   +----------------------------------------+
// The image sits at the top-left corner, so a box [x, y, w, h] of the
// detections is drawn at [x, y, w, h] x scale in the output.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "raven/io/records.h"
#include "raven/pipeline/frame_pipeline.h"

namespace raven::live {

struct TopDownMapOptions {
  // Farthest range drawn, metres: 60 m covers the thesis's road targets
  // (stop signs detected to about 45 m).
  double max_range_m = 60.0;
  // Distance between range rings, metres.
  double ring_step_m = 10.0;
  // Horizontal field of view drawn as two lines from the rig, degrees
  // (the rig's hfov_deg, thesis α_max); 0: not drawn.
  double hfov_deg = 0.0;
  std::string Check() const;
};

struct HudOptions {
  // Smallest width of the image part: the right image is scaled by the
  // smallest integer factor reaching it (nearest-neighbour, AnnotateObjects),
  // pixels. 640 keeps a 160x120 thesis frame readable.
  int min_image_width_px = 640;
  bool draw_objects = true;   // object windows with range and label (key 'o')
  bool draw_size = true;      // "w x h m" below each window
  bool draw_map = true;       // the top-down map panel (key 'm')
  bool draw_status = true;    // the status strip (key 'i')
  bool draw_truth = false;    // truth boxes, thin gray (raven view with truth.jsonl; key 't')
  // Width of the map panel as a fraction of the image part's height: 0.75
  // gives a 4:3 portrait panel whose rings are large enough to read.
  double map_width_fraction = 0.75;
  TopDownMapOptions map;
  std::string Check() const;
};

// What the status strip shows about the frame.
struct HudStatus {
  int64_t frame = -1;          // pair index
  double fps = 0;              // displayed frames per second (smoothed)
  double latency_ms = 0;       // CONTRACT latency of this frame
  double end_to_end_ms = 0;    // pair in memory -> display
  StageTimings timings;        // per stage
  int64_t frames_dropped = 0;  // newest-wins replacements so far (live cameras)
  bool paused = false;
  bool recording = false;
  std::string source;          // one line about the source
};

struct HudLayout {
  int scale = 1;        // image scale factor
  cv::Rect image_rect;  // where the scaled right image is
  cv::Rect map_rect;    // empty when the map is off
  cv::Rect status_rect; // empty when the status strip is off
};

// Draws the map of `objects` (x lateral, z forward, thesis frame) into
// `panel`, which must be CV_8UC3 and at least 40x40 (its size is kept): the
// rig at the bottom centre, rings every ring_step_m, one dot per object
// (green recognised, yellow not) with its range.
void DrawTopDownMap(const std::vector<Detection>& objects, const TopDownMapOptions& options,
                    cv::Mat& panel);

// right: CV_8UC3 (the image the boxes are in). out: the whole display;
// reallocated only when its size changes. Throws std::invalid_argument for
// bad options or an empty/non-colour image.
HudLayout DrawHud(const cv::Mat& right, const std::vector<Detection>& objects,
                  const HudStatus& status, const HudOptions& options, cv::Mat& out,
                  const std::vector<TruthObject>* truth = nullptr);

}  // namespace raven::live
