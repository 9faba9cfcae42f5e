// `raven simulate`: a synthetic stereo drive (or the cross-hair lab) with
// exact ground truth, in memory or written as a CONTRACT sequence folder:
//
//   DIR/rig.yml          the NOMINAL rig (what the manufacturer states)
//   DIR/left/000000.png  DIR/right/000000.png ...
//   DIR/truth.jsonl      one line per frame (CONTRACT "Ground truth")
//   DIR/scenario.json    the TRUE parameters: per-camera optics with
//                        distortion, misalignment, gains, noise, blur, aa,
//                        seed, scenario, and the rig position of every frame
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "raven/core/rig.h"
#include "raven/sim/renderer.h"
#include "raven/sim/scenario.h"
#include "raven/sim/scene.h"

namespace raven::sim {

// Owns the scene and the renderer (its precomputed rays and buffers): the
// way to render many frames of one scenario.
class Simulator {
 public:
  // Throws std::invalid_argument when options.Check() fails.
  explicit Simulator(const SimulationOptions& options);

  int frame_count() const { return options_.frames; }
  // Renders frame `frame` (0 <= frame < frame_count()) into out, reusing its
  // buffers. A frame renders identically alone or within a sequence.
  void Render(int frame, RenderedStereoFrame* out);

  // World position of the rig origin (right camera) in a frame.
  Vec3 RigPosition(int frame) const { return RigPositionWorld(options_, frame); }
  const SimulationOptions& options() const { return options_; }
  const Scene& scene() const { return scene_; }
  const SimCamera& left_camera() const { return renderer_->left_camera(); }
  const SimCamera& right_camera() const { return renderer_->right_camera(); }

  // The nominal rig that rig.yml records.
  Rig NominalRig() const;
  // scenario.json: the true parameters and the per-frame rig positions.
  std::string ScenarioJson() const;

 private:
  SimulationOptions options_;
  Scene scene_;
  std::unique_ptr<StereoRenderer> renderer_;
};

// Renders one stereo pair and its truth in memory (builds the scene; use a
// Simulator for many frames).
RenderedStereoFrame RenderStereoFrame(const SimulationOptions& options, int frame);

struct SimulateOutputOptions {
  bool force = false;        // replace a non-empty out_dir instead of refusing
  std::string preview_path;  // empty: none; else also write a side-by-side preview video
};

struct SimulationResult {
  int frames = 0;                // frames written
  int64_t object_boxes = 0;      // truth entries over all frames
  int64_t target_boxes = 0;      // ... of which signs, the vehicle or the cross-hair
  int distinct_objects = 0;      // objects seen in at least one frame
  double render_seconds = 0;     // ray casting and camera effects
  double total_seconds = 0;      // everything, including PNG encoding
  std::string out_dir;           // the folder written
  std::string preview_path;      // the preview written (may differ from the request: .avi fallback)
  std::string preview_note;      // why the preview differs from the request, else empty
};

// Called after each frame with (frames done, frames total).
using ProgressCallback = std::function<void(int, int)>;

// Renders the whole sequence into out_dir, whole or not at all: it renders
// into a temporary sibling folder and renames it onto out_dir at the end.
// Throws std::invalid_argument on bad options and std::runtime_error naming
// the path when out_dir exists and is not empty (unless output.force), is
// not a folder, or cannot be written. The preview (mp4v; MJPG .avi when mp4
// cannot be opened) is written atomically too.
SimulationResult Simulate(const SimulationOptions& options, const std::string& out_dir,
                          const SimulateOutputOptions& output = {},
                          const ProgressCallback& progress = {});

}  // namespace raven::sim
