// The stereo renderer: ray casting per sample through each camera's TRUE
// optics, with an object-id buffer from which exact ground truth follows.
//
// Why ray casting rather than rasterisation: lens distortion and the left
// sensor's misalignment are then exact (every sample's ray comes from the
// inverse camera model), and each sample knows which object it hit, which is
// what the truth needs (visible boxes, occlusion).
//
// Speed (single-threaded by design, so output and timing are
// deterministic): the ray of every sample is computed once per camera and
// reused for every frame; the image is split into tiles whose sample rays
// fit in a cone, and each frame every primitive's bounding sphere is tested
// against each tile's cone, so a ray only tests the few primitives of its
// tile. Ground, sky and the far band are analytic.
#pragma once

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "raven/io/records.h"
#include "raven/sim/optics.h"
#include "raven/sim/scenario.h"
#include "raven/sim/scene.h"

namespace raven::sim {

struct RenderStats {
  int64_t samples = 0;             // rays traced, both cameras
  int64_t intersection_tests = 0;  // ray-primitive tests, both cameras
};

struct RenderedStereoFrame {
  cv::Mat left;       // CV_8UC3 BGR, the left (misaligned) camera
  cv::Mat right;      // CV_8UC3 BGR, the right (reference) camera
  // CV_32SC1, right image: index into Scene::objects of the object most of
  // the pixel's samples hit, -1 where the environment (ground, sky) won.
  cv::Mat right_ids;
  TruthFrame truth;   // CONTRACT truth for this frame (right-image boxes)
  RenderStats stats;
};

class StereoRenderer {
 public:
  // Precomputes the sample rays of both cameras (aa x aa stratified
  // samples per pixel) and their tile cones. A tile_px covering the whole
  // image (one tile) disables culling: the plain reference path that tests
  // compare the culled one with, bit for bit. Throws std::invalid_argument
  // on aa outside [1, 8], tile_px < 2, or cameras of different sizes.
  StereoRenderer(const SimCamera& left, const SimCamera& right, const CameraEffects& left_effects,
                 const CameraEffects& right_effects, int aa, int tile_px);

  // Renders both cameras with the rig origin (the right camera's optical
  // centre) at rig_world, applies the camera effects (noise seeded from
  // noise_seed, so a frame renders identically alone or in a sequence), and
  // computes the truth of the right image. Reuses out's buffers: after the
  // first frame at a resolution it allocates only the truth records.
  void Render(const Scene& scene, int frame, const Vec3& rig_world, uint64_t noise_seed,
              RenderedStereoFrame* out);

  const SimCamera& left_camera() const { return cameras_[0]; }
  const SimCamera& right_camera() const { return cameras_[1]; }

 private:
  struct Tile {
    int x0, y0, x1, y1;            // pixel range [x0, x1) x [y0, y1)
    int sample_begin;              // first sample of the tile (tile-major order)
    Vec3 axis;                     // unit cone axis
    double cos_half, sin_half;     // cone half-angle over all its sample rays
  };
  struct RayMap {
    std::vector<float> a, b;       // sample ray (a, b, 1), rig axes
    std::vector<Tile> tiles;
    double sample_angle_rad = 0;   // angular size of one sample (texture filtering)
    // Largest spacing of neighbouring samples in a and in b over the image:
    // how far a sampled extent can fall short of the true one.
    double max_step_a = 0, max_step_b = 0;
  };
  struct Cull {
    Vec3 q;                        // sphere centre relative to the camera
    double dist = 0, sin_phi = 0, cos_phi = 0;
    bool active = false;
  };
  // Per object, per frame: where its samples were visible (nearest hit)
  // and where the ray met it at all, occluded or not.
  struct ObjectAccum {
    int visible = 0;
    int col_min = 0, col_max = 0, row_min = 0, row_max = 0;
    double vis_a_min = 0, vis_a_max = 0, vis_b_min = 0, vis_b_max = 0;
    double pot_a_min = 0, pot_a_max = 0, pot_b_min = 0, pot_b_max = 0;
    double vis_depth_min = 0;
    bool any_potential = false;
    // Exact silhouette of the object's primitives in ray space (a, b).
    bool silhouette_ok = true;
    double sil_a_min = 0, sil_a_max = 0, sil_b_min = 0, sil_b_max = 0;
    bool any_silhouette = false;
  };

  void BuildRayMap(const SimCamera& camera, RayMap* map) const;
  void CullTiles(const Scene& scene, int frame, const RayMap& map, const Vec3& origin);
  template <bool kTruth>
  void TraceCamera(const Scene& scene, const RayMap& map, const Vec3& origin, cv::Mat* ids,
                   RenderStats* stats);
  void FinishImage(const CameraEffects& effects, uint64_t seed, cv::Mat* out);
  void ComputeTruth(const Scene& scene, int frame, const Vec3& rig_world, TruthFrame* truth);

  SimCamera cameras_[2];         // 0 = left, 1 = right
  CameraEffects effects_[2];
  int aa_ = 1;
  int tile_px_ = 8;
  RayMap maps_[2];
  // Per-frame work buffers, allocated once.
  cv::Mat radiance_;             // CV_32FC3, 0..255
  cv::Mat blurred_;
  std::vector<Cull> cull_;
  std::vector<int> list_begin_;  // per tile, into list_items_ (CSR)
  std::vector<int> list_items_;
  std::vector<ObjectAccum> accum_;
  std::vector<int> sample_ids_;
};

}  // namespace raven::sim
