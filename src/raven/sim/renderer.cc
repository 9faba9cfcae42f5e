#include "raven/sim/renderer.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

#include "raven/sim/noise.h"

namespace raven::sim {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// Rays start this far (depth, metres) in front of the optical centre.
constexpr double kTMin = 1e-3;

}  // namespace

StereoRenderer::StereoRenderer(const SimCamera& left, const SimCamera& right,
                               const CameraEffects& left_effects,
                               const CameraEffects& right_effects, int aa, int tile_px)
    : cameras_{left, right}, effects_{left_effects, right_effects}, aa_(aa), tile_px_(tile_px) {
  if (aa < 1 || aa > 8) throw std::invalid_argument("StereoRenderer: aa must be in [1, 8]");
  if (tile_px < 2) throw std::invalid_argument("StereoRenderer: tile_px must be >= 2");
  if (left.width() != right.width() || left.height() != right.height())
    throw std::invalid_argument("StereoRenderer: both cameras must have the same image size");
  for (const CameraEffects* e : {&left_effects, &right_effects})
    if (const std::string err = e->Check(); !err.empty())
      throw std::invalid_argument("StereoRenderer: " + err);
  for (int c = 0; c < 2; ++c) BuildRayMap(cameras_[c], &maps_[c]);
  radiance_.create(left.height(), left.width(), CV_32FC3);
  sample_ids_.resize(static_cast<size_t>(aa_) * aa_);
}

void StereoRenderer::BuildRayMap(const SimCamera& camera, RayMap* map) const {
  const int w = camera.width(), h = camera.height();
  const int per_pixel = aa_ * aa_;
  map->a.resize(static_cast<size_t>(w) * h * per_pixel);
  map->b.resize(map->a.size());
  map->tiles.clear();
  const CameraIntrinsics& k = camera.intrinsics();
  map->sample_angle_rad = std::atan(2.0 / (k.fx + k.fy)) / aa_;
  int next = 0;
  for (int ty = 0; ty < h; ty += tile_px_) {
    for (int tx = 0; tx < w; tx += tile_px_) {
      Tile tile;
      tile.x0 = tx;
      tile.y0 = ty;
      tile.x1 = std::min(w, tx + tile_px_);
      tile.y1 = std::min(h, ty + tile_px_);
      tile.sample_begin = next;
      Vec3 sum{0, 0, 0};
      for (int y = tile.y0; y < tile.y1; ++y) {
        for (int x = tile.x0; x < tile.x1; ++x) {
          for (int sy = 0; sy < aa_; ++sy) {
            for (int sx = 0; sx < aa_; ++sx) {
              // Stratified sub-sample centres: the pixel covers
              // [x - 0.5, x + 0.5] x [y - 0.5, y + 0.5].
              const cv::Point2d pixel(x - 0.5 + (sx + 0.5) / aa_, y - 0.5 + (sy + 0.5) / aa_);
              const auto ray = camera.RayAt(pixel);
              if (!ray)
                throw std::invalid_argument("camera model cannot be inverted at pixel (" +
                                            std::to_string(pixel.x) + ", " +
                                            std::to_string(pixel.y) + ")");
              map->a[next] = static_cast<float>(ray->x);
              map->b[next] = static_cast<float>(ray->y);
              sum += Normalized(Vec3(map->a[next], map->b[next], 1.0));
              ++next;
            }
          }
        }
      }
      tile.axis = Normalized(sum);
      double cos_min = 1.0;
      for (int i = tile.sample_begin; i < next; ++i)
        cos_min = std::min(cos_min, Dot(tile.axis, Normalized(Vec3(map->a[i], map->b[i], 1.0))));
      // A hair of margin for rounding.
      tile.cos_half = std::max(-1.0, cos_min - 1e-9);
      tile.sin_half = std::sqrt(std::max(0.0, 1.0 - tile.cos_half * tile.cos_half));
      map->tiles.push_back(tile);
    }
  }
  // Sample spacing, probed on a coarse grid (it varies smoothly with
  // distortion); 10 % margin.
  const double d = 1.0 / aa_;
  map->max_step_a = map->max_step_b = 0;
  for (int y = 0; y <= h; y += std::max(1, h / 16))
    for (int x = 0; x <= w; x += std::max(1, w / 16)) {
      const cv::Point2d p(x - 0.5, y - 0.5);
      const auto r0 = camera.RayAt(p), rx = camera.RayAt(p + cv::Point2d(d, 0)),
                 ry = camera.RayAt(p + cv::Point2d(0, d));
      if (!r0 || !rx || !ry) continue;
      map->max_step_a = std::max({map->max_step_a, std::abs(rx->x - r0->x), std::abs(ry->x - r0->x)});
      map->max_step_b = std::max({map->max_step_b, std::abs(rx->y - r0->y), std::abs(ry->y - r0->y)});
    }
  map->max_step_a *= 1.1;
  map->max_step_b *= 1.1;
}

void StereoRenderer::CullTiles(const Scene& scene, int frame, const RayMap& map,
                               const Vec3& origin) {
  const size_t n = scene.primitives.size();
  cull_.resize(n);
  for (size_t i = 0; i < n; ++i) {
    const Primitive& p = scene.primitives[i];
    Cull& c = cull_[i];
    c.active = p.object < 0 || scene.objects[p.object].frame < 0 ||
               scene.objects[p.object].frame == frame;
    if (!c.active) continue;
    c.q = p.centre - origin;
    c.dist = Norm(c.q);
    const double r = p.bound_radius * (1.0 + 1e-9) + 1e-9;
    c.sin_phi = c.dist > r ? r / c.dist : 1.0;
    c.cos_phi = std::sqrt(std::max(0.0, 1.0 - c.sin_phi * c.sin_phi));
  }
  list_begin_.resize(map.tiles.size() + 1);
  list_items_.clear();
  if (map.tiles.size() == 1) {
    // One tile: the reference path, every active primitive for every ray.
    list_begin_[0] = 0;
    for (size_t i = 0; i < n; ++i)
      if (cull_[i].active) list_items_.push_back(static_cast<int>(i));
    list_begin_[1] = static_cast<int>(list_items_.size());
    return;
  }
  for (size_t t = 0; t < map.tiles.size(); ++t) {
    const Tile& tile = map.tiles[t];
    list_begin_[t] = static_cast<int>(list_items_.size());
    for (size_t i = 0; i < n; ++i) {
      const Cull& c = cull_[i];
      if (!c.active) continue;
      if (c.sin_phi >= 1.0) {  // the camera is inside the bounding sphere
        list_items_.push_back(static_cast<int>(i));
        continue;
      }
      // The sphere meets the cone iff the angle between the axis and the
      // sphere centre is at most half-angle + the sphere's angular radius.
      const double cos_psi = Dot(tile.axis, c.q) / c.dist;
      const double cos_limit = tile.cos_half * c.cos_phi - tile.sin_half * c.sin_phi;
      if (cos_psi >= cos_limit) list_items_.push_back(static_cast<int>(i));
    }
  }
  list_begin_[map.tiles.size()] = static_cast<int>(list_items_.size());
}

template <bool kTruth>
void StereoRenderer::TraceCamera(const Scene& scene, const RayMap& map, const Vec3& origin,
                                 cv::Mat* ids, RenderStats* stats) {
  const int per_pixel = aa_ * aa_;
  const double inv_samples = 1.0 / per_pixel;
  const Primitive* prims = scene.primitives.data();
  int64_t tests = 0;
  for (size_t t = 0; t < map.tiles.size(); ++t) {
    const Tile& tile = map.tiles[t];
    const int* items = list_items_.data() + list_begin_[t];
    const int n_items = list_begin_[t + 1] - list_begin_[t];
    int s = tile.sample_begin;
    for (int y = tile.y0; y < tile.y1; ++y) {
      cv::Vec3f* row = radiance_.ptr<cv::Vec3f>(y);
      int* id_row = kTruth ? ids->ptr<int>(y) : nullptr;
      for (int x = tile.x0; x < tile.x1; ++x) {
        Colour sum{0, 0, 0};
        for (int k = 0; k < per_pixel; ++k, ++s) {
          Ray ray;
          ray.origin = origin;
          ray.a = map.a[s];
          ray.b = map.b[s];
          double best_t = kInf;
          int best = -1, best_part = 0;
          const double env_t = EnvironmentDepth(scene, ray);
          for (int i = 0; i < n_items; ++i) {
            const Primitive& p = prims[items[i]];
            int part = 0;
            const double th = IntersectPrimitive(scene, p, ray, kTMin, &part);
            if (!(th < env_t)) continue;
            if constexpr (kTruth) {
              if (p.object >= 0) {
                ObjectAccum& acc = accum_[p.object];
                if (!acc.any_potential) {
                  acc.any_potential = true;
                  acc.pot_a_min = acc.pot_a_max = ray.a;
                  acc.pot_b_min = acc.pot_b_max = ray.b;
                } else {
                  acc.pot_a_min = std::min(acc.pot_a_min, ray.a);
                  acc.pot_a_max = std::max(acc.pot_a_max, ray.a);
                  acc.pot_b_min = std::min(acc.pot_b_min, ray.b);
                  acc.pot_b_max = std::max(acc.pot_b_max, ray.b);
                }
              }
            }
            if (th < best_t) {
              best_t = th;
              best = items[i];
              best_part = part;
            }
          }
          tests += n_items;
          Colour c;
          int object = -1;
          if (best >= 0) {
            c = ShadePrimitive(scene, prims[best], best_part, ray, best_t, map.sample_angle_rad);
            object = prims[best].object;
          } else {
            double depth;
            c = ShadeEnvironment(scene, ray, map.sample_angle_rad, &depth);
          }
          sum += c;
          if constexpr (kTruth) {
            sample_ids_[k] = object;
            if (object >= 0) {
              ObjectAccum& acc = accum_[object];
              if (acc.visible == 0) {
                acc.col_min = acc.col_max = x;
                acc.row_min = acc.row_max = y;
                acc.vis_a_min = acc.vis_a_max = ray.a;
                acc.vis_b_min = acc.vis_b_max = ray.b;
                acc.vis_depth_min = best_t;
              } else {
                acc.col_min = std::min(acc.col_min, x);
                acc.col_max = std::max(acc.col_max, x);
                acc.row_min = std::min(acc.row_min, y);
                acc.row_max = std::max(acc.row_max, y);
                acc.vis_a_min = std::min(acc.vis_a_min, ray.a);
                acc.vis_a_max = std::max(acc.vis_a_max, ray.a);
                acc.vis_b_min = std::min(acc.vis_b_min, ray.b);
                acc.vis_b_max = std::max(acc.vis_b_max, ray.b);
                acc.vis_depth_min = std::min(acc.vis_depth_min, best_t);
              }
              ++acc.visible;
            }
          }
        }
        row[x] = cv::Vec3f(static_cast<float>(sum.x * inv_samples * 255.0),
                           static_cast<float>(sum.y * inv_samples * 255.0),
                           static_cast<float>(sum.z * inv_samples * 255.0));
        if constexpr (kTruth) {
          // The id most samples hit (ties: the first sample's order).
          int best_id = sample_ids_[0], best_count = 0;
          for (int i = 0; i < per_pixel; ++i) {
            int count = 0;
            for (int j = 0; j < per_pixel; ++j) count += sample_ids_[j] == sample_ids_[i];
            if (count > best_count) {
              best_count = count;
              best_id = sample_ids_[i];
            }
          }
          id_row[x] = best_id;
        }
      }
    }
  }
  stats->samples += static_cast<int64_t>(map.a.size());
  stats->intersection_tests += tests;
}

void StereoRenderer::FinishImage(const CameraEffects& effects, uint64_t seed, cv::Mat* out) {
  const cv::Mat* src = &radiance_;
  if (effects.blur_sigma_px > 0) {
    cv::GaussianBlur(radiance_, blurred_, cv::Size(0, 0), effects.blur_sigma_px,
                     effects.blur_sigma_px, cv::BORDER_REFLECT);
    src = &blurred_;
  }
  out->create(radiance_.size(), CV_8UC3);
  // Gains are given in R, G, B order; the image is BGR.
  const float gain[3] = {static_cast<float>(effects.gain_rgb[2]),
                         static_cast<float>(effects.gain_rgb[1]),
                         static_cast<float>(effects.gain_rgb[0])};
  const float offset[3] = {static_cast<float>(effects.offset_rgb[2]),
                           static_cast<float>(effects.offset_rgb[1]),
                           static_cast<float>(effects.offset_rgb[0])};
  const bool noisy = effects.noise_sigma > 0;
  GaussianSource gauss(seed);
  const float sigma = static_cast<float>(effects.noise_sigma);
  for (int y = 0; y < src->rows; ++y) {
    const cv::Vec3f* in = src->ptr<cv::Vec3f>(y);
    cv::Vec3b* o = out->ptr<cv::Vec3b>(y);
    for (int x = 0; x < src->cols; ++x) {
      for (int c = 0; c < 3; ++c) {
        float v = in[x][c] * gain[c] + offset[c];
        if (noisy) v += sigma * static_cast<float>(gauss.Next());
        o[x][c] = cv::saturate_cast<uchar>(v);
      }
    }
  }
}

void StereoRenderer::Render(const Scene& scene, int frame, const Vec3& rig_world,
                            uint64_t noise_seed, RenderedStereoFrame* out) {
  out->stats = RenderStats{};
  const int w = cameras_[1].width(), h = cameras_[1].height();
  if (radiance_.rows != h || radiance_.cols != w) radiance_.create(h, w, CV_32FC3);
  out->right_ids.create(h, w, CV_32SC1);
  accum_.assign(scene.objects.size(), ObjectAccum{});

  for (int c = 0; c < 2; ++c) {
    const cv::Point3d centre = cameras_[c].centre_in_rig_m();
    const Vec3 origin = rig_world + Vec3(centre.x, centre.y, centre.z);
    CullTiles(scene, frame, maps_[c], origin);
    if (c == 1) {
      TraceCamera<true>(scene, maps_[c], origin, &out->right_ids, &out->stats);
    } else {
      TraceCamera<false>(scene, maps_[c], origin, nullptr, &out->stats);
    }
    FinishImage(effects_[c], DeriveSeed(noise_seed, 17, static_cast<uint64_t>(c)),
                c == 0 ? &out->left : &out->right);
  }
  out->truth.frame = frame;
  ComputeTruth(scene, frame, rig_world, &out->truth);
}

void StereoRenderer::ComputeTruth(const Scene& scene, int frame, const Vec3& rig_world,
                                  TruthFrame* truth) {
  truth->objects.clear();
  const SimCamera& left = cameras_[0];
  const SimCamera& right = cameras_[1];
  const RayMap& map = maps_[1];
  const double w = right.width(), h = right.height();
  // Exact silhouettes (ray space, from the right camera) of the objects seen.
  for (const Primitive& p : scene.primitives) {
    if (p.object < 0) continue;
    ObjectAccum& acc = accum_[p.object];
    if (acc.visible == 0 || !acc.silhouette_ok) continue;
    double a0, a1, b0, b1;
    if (!PrimitiveRayBounds(p, rig_world, &a0, &a1, &b0, &b1)) {
      acc.silhouette_ok = false;
      continue;
    }
    if (!acc.any_silhouette) {
      acc.any_silhouette = true;
      acc.sil_a_min = a0;
      acc.sil_a_max = a1;
      acc.sil_b_min = b0;
      acc.sil_b_max = b1;
    } else {
      acc.sil_a_min = std::min(acc.sil_a_min, a0);
      acc.sil_a_max = std::max(acc.sil_a_max, a1);
      acc.sil_b_min = std::min(acc.sil_b_min, b0);
      acc.sil_b_max = std::max(acc.sil_b_max, b1);
    }
  }
  for (size_t i = 0; i < scene.objects.size(); ++i) {
    const SceneObject& o = scene.objects[i];
    const ObjectAccum& acc = accum_[i];
    if (!o.in_truth || acc.visible == 0) continue;
    if (o.frame >= 0 && o.frame != frame) continue;
    // Reference depth: the front face, unless the rig has passed it or it
    // is out of view and only deeper parts (a building's side) show; then
    // the nearest visible point.
    const double z_front = o.z_front - rig_world.z;
    double z_ref = z_front;
    if (!(z_front > 0.05) || acc.vis_depth_min > 1.02 * z_front + 0.05) z_ref = acc.vis_depth_min;

    // The analytic rectangle at z_ref (rig frame): the front rectangle (sign
    // plate shape, SUV rear, crown + trunk, ...) cut to the object's exact
    // silhouette, so that e.g. the SUV ends where its tyres meet the ground
    // in the image rather than at the ground line under its rear face.
    double x0 = o.x0 - rig_world.x, x1 = o.x1 - rig_world.x;
    double y0 = o.y0 - rig_world.y, y1 = o.y1 - rig_world.y;
    if (acc.silhouette_ok && acc.any_silhouette) {
      x0 = std::max(x0, acc.sil_a_min * z_ref);
      x1 = std::min(x1, acc.sil_a_max * z_ref);
      y0 = std::max(y0, acc.sil_b_min * z_ref);
      y1 = std::min(y1, acc.sil_b_max * z_ref);
    }
    const bool analytic_ok = x1 > x0 && y1 > y0;

    // Which sides does the image border cut? Walk each edge through the
    // true optics (distortion bends straight edges); a side is cut when its
    // edge leaves the image across that side's border.
    bool clipped[4] = {false, false, false, false};  // left (x0), right (x1), bottom (y0), top (y1)
    if (analytic_ok) {
      constexpr int kEdgeSamples = 16;
      for (int k = 0; k <= kEdgeSamples; ++k) {
        const double f = static_cast<double>(k) / kEdgeSamples;
        const double xs = x0 + f * (x1 - x0), ys = y0 + f * (y1 - y0);
        const auto l = right.Project({x0, ys, z_ref}), r = right.Project({x1, ys, z_ref});
        const auto b = right.Project({xs, y0, z_ref}), t = right.Project({xs, y1, z_ref});
        clipped[0] = clipped[0] || !l || l->x < -0.5;
        clipped[1] = clipped[1] || !r || r->x > w - 0.5;
        clipped[2] = clipped[2] || !b || b->y > h - 0.5;  // rows grow downward
        clipped[3] = clipped[3] || !t || t->y < -0.5;
      }
    }
    // A side keeps its analytic position when the border does not cut it,
    // nothing occludes it (its outermost sample is visible), and samples
    // reached it (within a few sample spacings: a far pole thinner than a
    // sample leaves no trace in the image, so it must not stretch the
    // rectangle). Otherwise it is clamped to the visible extent at z_ref.
    // Fully visible objects thus get their exact rectangle, without pixel
    // quantisation.
    const double tol_a = 2.5 * map.max_step_a, tol_b = 2.5 * map.max_step_b;
    const bool keep[4] = {
        analytic_ok && !clipped[0] && acc.vis_a_min == acc.pot_a_min &&
            acc.pot_a_min - x0 / z_ref <= tol_a,
        analytic_ok && !clipped[1] && acc.vis_a_max == acc.pot_a_max &&
            x1 / z_ref - acc.pot_a_max <= tol_a,
        analytic_ok && !clipped[2] && acc.vis_b_min == acc.pot_b_min &&
            acc.pot_b_min - y0 / z_ref <= tol_b,
        analytic_ok && !clipped[3] && acc.vis_b_max == acc.pot_b_max &&
            y1 / z_ref - acc.pot_b_max <= tol_b};
    double vx0 = keep[0] ? x0 : acc.vis_a_min * z_ref;
    double vx1 = keep[1] ? x1 : acc.vis_a_max * z_ref;
    double vy0 = keep[2] ? y0 : acc.vis_b_min * z_ref;
    double vy1 = keep[3] ? y1 : acc.vis_b_max * z_ref;
    if (analytic_ok) {  // never beyond the analytic rectangle
      vx0 = std::max(vx0, x0);
      vx1 = std::min(vx1, x1);
      vy0 = std::max(vy0, y0);
      vy1 = std::min(vy1, y1);
    }
    // Seen only outside its front rectangle (e.g. through a side face).
    if (!(vx1 >= vx0)) {
      vx0 = acc.vis_a_min * z_ref;
      vx1 = acc.vis_a_max * z_ref;
    }
    if (!(vy1 >= vy0)) {
      vy0 = acc.vis_b_min * z_ref;
      vy1 = acc.vis_b_max * z_ref;
    }
    TruthObject t;
    t.id = o.id;
    t.label = o.label;
    t.bbox = BoxPx{static_cast<double>(acc.col_min), static_cast<double>(acc.row_min),
                   static_cast<double>(acc.col_max - acc.col_min + 1),
                   static_cast<double>(acc.row_max - acc.row_min + 1)};
    t.position_m = {0.5 * (vx0 + vx1), 0.5 * (vy0 + vy1), z_ref};
    t.size_m = {vx1 - vx0, vy1 - vy0};
    const cv::Point3d p(t.position_m[0], t.position_m[1], t.position_m[2]);
    // The disparity of the rig as designed, cameras aimed parallel: a yaw
    // of the left camera is an error that ranging must remove, not part of
    // the truth (its sensor misalignment in pixel space, shift and roll,
    // is kept: it is what the pixels show after registration to first order).
    const SimCamera* left_for_truth = &left;
    SimCamera unturned;
    if (left.misalignment().yaw_deg != 0.0) {
      Misalignment m = left.misalignment();
      m.yaw_deg = 0.0;
      unturned = SimCamera(left.intrinsics(), m, left.centre_in_rig_m());
      left_for_truth = &unturned;
    }
    const auto ur = right.Project(p), ul = left_for_truth->Project(p);
    t.disparity_px = (ur && ul) ? ul->x - ur->x : 0.0;
    truth->objects.push_back(std::move(t));
  }
}

}  // namespace raven::sim
