#include "raven/sim/scene.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

#include "raven/sim/noise.h"

namespace raven::sim {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Outdoor palette, BGR.
constexpr Colour kHorizon = Bgr(226, 216, 204);
constexpr Colour kZenith = Bgr(200, 140, 82);
constexpr Colour kCloud = Bgr(246, 245, 243);
constexpr Colour kAsphalt = Bgr(92, 90, 88);
constexpr Colour kEdgeLine = Bgr(226, 230, 232);
constexpr Colour kCentreLine = Bgr(40, 185, 228);
constexpr Colour kGravel = Bgr(112, 128, 140);
constexpr Colour kGrass = Bgr(52, 122, 80);
constexpr Colour kDryGrass = Bgr(60, 118, 128);
constexpr Colour kFarTrees = Bgr(66, 96, 72);
constexpr Colour kFarHills = Bgr(110, 120, 100);

inline double Clamp01(double v) { return v < 0 ? 0 : (v > 1 ? 1 : v); }
inline double SmoothStep(double e0, double e1, double x) {
  const double t = Clamp01((x - e0) / (e1 - e0));
  return t * t * (3.0 - 2.0 * t);
}
inline double Frac(double x) { return x - std::floor(x); }

// Fraction of the interval [x - w/2, x + w/2] covered by [lo, hi]: a box-
// filtered stripe, so thin road markings fade instead of aliasing far away.
inline double Coverage(double x, double w, double lo, double hi) {
  w = std::max(w, 1e-6);
  const double a = std::max(x - 0.5 * w, lo), b = std::min(x + 0.5 * w, hi);
  return b > a ? (b - a) / w : 0.0;
}

// Coverage of a periodic dash pattern [0, on) in each period.
inline double DashCoverage(double z, double w, double period, double on) {
  if (w >= period) return on / period;
  const double z0 = z - 0.5 * w, z1 = z + 0.5 * w;
  // Integral of the dash indicator from -inf (relative) to x.
  auto integral = [&](double x) {
    const double k = std::floor(x / period);
    return k * on + std::min(x - k * period, on);
  };
  return (integral(z1) - integral(z0)) / w;
}

double Light(const Scene& s, const Vec3& n) {
  const double sun = std::max(0.0, Dot(n, s.sun_direction));
  // A sky dome brighter overhead than at the horizon.
  const double sky = s.ambient * (0.8 + 0.2 * n.y);
  return sky + s.diffuse * sun;
}

inline double Grime(const Material& m, double s, double t, double footprint_m) {
  if (m.noise_amplitude <= 0) return 1.0;
  const double inv = 1.0 / m.noise_scale_m;
  return 1.0 + m.noise_amplitude * (2.0 * Fbm2(s * inv, t * inv, 3, m.seed, footprint_m * inv) - 1.0);
}

Colour FacadeAlbedo(const Material& m, double h, double y, double footprint_m) {
  const double wall = Grime(m, h, y, footprint_m);
  const Colour wall_colour = m.albedo * wall;
  const double col = std::floor(h / m.cell_w_m);
  const double row = std::floor(y / m.cell_h_m);
  const double fx = h - col * m.cell_w_m;
  const double fy = y - row * m.cell_h_m;
  const double x0 = 0.5 * (m.cell_w_m - m.window_w_m);
  const double y0 = 0.9;
  // Per-window tint: some lit, some with blinds, as real facades are.
  const double tint =
      0.55 + 0.9 * (HashLattice(static_cast<int32_t>(col), static_cast<int32_t>(row), 5, m.seed) >>
                    8) / 16777215.0;
  const double gradient = 1.0 + 0.35 * Clamp01((fy - y0) / m.window_h_m);
  const Colour glass = m.albedo2 * (tint * gradient);
  const bool in_window = row >= 0 && fx >= x0 && fx < x0 + m.window_w_m && fy >= y0 &&
                         fy < y0 + m.window_h_m;
  const Colour detailed = in_window ? glass : wall_colour;
  // Far away, blend to the average so the window grid does not alias.
  const double lod = SmoothStep(0.25 * m.window_w_m, 0.9 * m.window_w_m, footprint_m);
  if (lod <= 0) return detailed;
  const double area = (m.window_w_m * m.window_h_m) / (m.cell_w_m * m.cell_h_m);
  const Colour average = Lerp(wall_colour, m.albedo2 * 1.1, area);
  return Lerp(detailed, average, lod);
}

Colour SkyColour(const Scene& scene, const Ray& ray, double sample_angle_rad) {
  const Vec3 d = Normalized(ray.direction());
  const double e = d.y;
  Colour c = Lerp(kHorizon, kZenith, std::sqrt(Clamp01(e)));
  if (e > 0.015) {
    // Clouds on a plane 1500 m up, seen with parallax from the camera.
    constexpr double kCloudHeight = 1500.0, kCloudCell = 900.0;
    const double k = kCloudHeight / e;
    const double px = ray.origin.x + d.x * k, pz = ray.origin.z + d.z * k;
    const double footprint = sample_angle_rad * k / (e * kCloudCell);
    const double n = Fbm2(px / kCloudCell, pz / kCloudCell, 4, scene.seed + 101, footprint);
    const double cover = SmoothStep(0.5, 0.72, n) * SmoothStep(0.015, 0.12, e);
    c = Lerp(c, kCloud * (0.86 + 0.14 * n), 0.85 * cover);
  }
  return c;
}

// Height of the distant band (hills with a tree line on top) at world x.
double BackdropHeightExact(const Scene& scene, double x) {
  const double hills = 6.0 + 34.0 * Fbm2(x / 450.0, 0.37, 3, scene.seed + 201, 0.0);
  const double trees = 4.0 + 9.0 * Fbm2(x / 14.0, 1.91, 3, scene.seed + 202, 0.0);
  return hills + trees;
}

// The band's profile is a pure function of x: tabulated once per scene
// (Scene::PrepareEnvironment), since it is needed by every sky sample.
double BackdropHeight(const Scene& scene, double x) {
  const std::vector<float>& table = scene.backdrop_profile;
  if (table.empty()) return BackdropHeightExact(scene, x);
  const double u = (x - scene.backdrop_profile_x0_m) / scene.backdrop_profile_step_m;
  if (u <= 0 || u >= table.size() - 1.0) return BackdropHeightExact(scene, x);
  const size_t i = static_cast<size_t>(u);
  const double f = u - i;
  return table[i] + (table[i + 1] - table[i]) * f;
}

Colour GroundAlbedo(const Scene& scene, double x, double z, double fp_across, double fp_along) {
  const double ax = std::abs(x);
  const double lw = scene.lane_width_m;
  const double fp = std::sqrt(fp_across * fp_along);
  Colour c;
  if (ax < lw + 0.5 * fp_across) {
    const double grain = Fbm2(x / 1.6, z / 1.6, 5, scene.seed + 301, fp / 1.6);
    c = kAsphalt * (0.78 + 0.44 * grain);
    // Solid edge lines (15 cm) just inside the road edge, a dashed yellow
    // centre line (12 cm, 3 m dashes every 12 m), both slightly worn.
    const double edge = Coverage(ax, fp_across, lw - 0.2, lw - 0.05);
    double centre = Coverage(x, fp_across, -0.06, 0.06);
    if (centre > 0) centre *= DashCoverage(z, fp_along, 12.0, 3.0);
    if (edge > 0 || centre > 0) {
      const double wear = 0.85 + 0.3 * Fbm2(x / 0.4, z / 0.4, 2, scene.seed + 302, fp / 0.4);
      c = Lerp(c, kEdgeLine * wear, Clamp01(edge));
      c = Lerp(c, kCentreLine * wear, Clamp01(centre));
    }
  }
  if (ax >= lw - 0.5 * fp_across) {
    Colour verge;
    if (ax < lw + scene.shoulder_width_m) {
      verge = kGravel * (0.75 + 0.5 * Fbm2(x / 0.5, z / 0.5, 3, scene.seed + 303, fp / 0.5));
    } else {
      const double patch = Fbm2(x / 7.0, z / 7.0, 3, scene.seed + 304, fp / 7.0);
      const double blades = Fbm2(x / 0.35, z / 0.35, 3, scene.seed + 305, fp / 0.35);
      verge = Lerp(kGrass, kDryGrass, SmoothStep(0.45, 0.7, patch)) * (0.7 + 0.6 * blades);
    }
    // Blend across the road edge by footprint (only matters far away).
    const double road_part = Coverage(ax, fp_across, -1e9, lw);
    c = ax < lw + 0.5 * fp_across ? Lerp(verge, c, road_part) : verge;
  }
  for (const GroundShadow& s : scene.shadows) {
    const double dx = (x - s.cx) / s.rx, dz = (z - s.cz) / s.rz;
    const double r2 = dx * dx + dz * dz;
    if (r2 < 1.0) c = c * (1.0 - s.darkness * SmoothStep(0.0, 1.0, 1.0 - r2));
  }
  return c;
}

Colour LabAlbedo(const Scene& scene, int surface, double u, double v, double fp) {
  switch (surface) {
    case 0: {  // floor: 30 cm vinyl tiles with grout
      constexpr double kTile = 0.3;
      const int iu = static_cast<int>(std::floor(u / kTile)), iv = static_cast<int>(std::floor(v / kTile));
      const double shade = 0.9 + 0.2 * (HashLattice(iu, iv, 1, scene.seed + 401) >> 8) / 16777215.0;
      Colour c = Bgr(150, 150, 146) * shade;
      const double grout = std::max(Coverage(Frac(u / kTile) * kTile, fp, 0.0, 0.006),
                                    Coverage(Frac(v / kTile) * kTile, fp, 0.0, 0.006));
      return Lerp(c, Bgr(100, 100, 100), Clamp01(grout));
    }
    case 1:  // wall: white paint, faint roller texture
      return Bgr(226, 229, 231) * (0.97 + 0.06 * Fbm2(u / 0.3, v / 0.3, 3, scene.seed + 402, fp / 0.3));
    default:  // ceiling
      return Bgr(214, 214, 214) * (0.97 + 0.06 * Fbm2(u / 0.5, v / 0.5, 2, scene.seed + 403, fp / 0.5));
  }
}

}  // namespace

// ---- MipTexture -----------------------------------------------------------

MipTexture::MipTexture(const cv::Mat& bgra) {
  if (bgra.empty() || bgra.type() != CV_8UC4)
    throw std::invalid_argument("MipTexture: expected a non-empty CV_8UC4 image");
  cv::Mat level(bgra.size(), CV_32FC4);
  for (int r = 0; r < bgra.rows; ++r) {
    const cv::Vec4b* in = bgra.ptr<cv::Vec4b>(r);
    cv::Vec4f* out = level.ptr<cv::Vec4f>(r);
    for (int c = 0; c < bgra.cols; ++c) {
      const float a = in[c][3] / 255.0f;
      out[c] = cv::Vec4f(in[c][0] / 255.0f * a, in[c][1] / 255.0f * a, in[c][2] / 255.0f * a, a);
    }
  }
  levels_.push_back(level);
  while (levels_.back().cols > 4 && levels_.back().rows > 4) {
    cv::Mat next;
    cv::resize(levels_.back(), next, cv::Size(levels_.back().cols / 2, levels_.back().rows / 2), 0,
               0, cv::INTER_AREA);
    levels_.push_back(next);
  }
}

namespace {
inline cv::Vec4f Bilinear(const cv::Mat& m, double s, double t) {
  const double x = s * m.cols - 0.5, y = t * m.rows - 0.5;
  const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  const float fx = static_cast<float>(x - x0), fy = static_cast<float>(y - y0);
  const int xa = std::clamp(x0, 0, m.cols - 1), xb = std::clamp(x0 + 1, 0, m.cols - 1);
  const int ya = std::clamp(y0, 0, m.rows - 1), yb = std::clamp(y0 + 1, 0, m.rows - 1);
  const cv::Vec4f* ra = m.ptr<cv::Vec4f>(ya);
  const cv::Vec4f* rb = m.ptr<cv::Vec4f>(yb);
  return (ra[xa] * (1 - fx) + ra[xb] * fx) * (1 - fy) + (rb[xa] * (1 - fx) + rb[xb] * fx) * fy;
}
}  // namespace

double MipTexture::Alpha(double s, double t) const { return Bilinear(levels_.front(), s, t)[3]; }

Colour MipTexture::Sample(double s, double t, double footprint_texels) const {
  int level = 0;
  if (footprint_texels > 1.0)
    level = std::min(static_cast<int>(levels_.size()) - 1,
                     static_cast<int>(std::floor(std::log2(footprint_texels))));
  const cv::Vec4f v = Bilinear(levels_[level], s, t);
  if (v[3] < 1e-4f) return {0, 0, 0};
  const double inv = 1.0 / v[3];
  return {v[0] * inv, v[1] * inv, v[2] * inv};
}

// ---- Scene builders ---------------------------------------------------------

void Scene::PrepareEnvironment() {
  backdrop_profile.clear();
  if (environment != Environment::kOutdoor) return;
  // 0.25 m steps over +-2.5 km: finer than the tree-line noise (14 m cells).
  backdrop_profile_x0_m = -2500.0;
  backdrop_profile_step_m = 0.25;
  const int n = static_cast<int>(5000.0 / backdrop_profile_step_m) + 1;
  backdrop_profile.resize(n);
  for (int i = 0; i < n; ++i)
    backdrop_profile[i] = static_cast<float>(
        BackdropHeightExact(*this, backdrop_profile_x0_m + i * backdrop_profile_step_m));
}

void Scene::AddBox(int object, const Vec3& min, const Vec3& max,
                   const std::array<int, 6>& face_materials) {
  Primitive p;
  p.kind = PrimitiveKind::kBox;
  p.object = object;
  p.centre = (min + max) * 0.5;
  p.half = (max - min) * 0.5;
  if (p.half.x <= 0 || p.half.y <= 0 || p.half.z <= 0)
    throw std::invalid_argument("Scene::AddBox: empty box");
  p.material = face_materials;
  p.bound_radius = Norm(p.half);
  primitives.push_back(p);
}

void Scene::AddFacingQuad(int object, const Vec3& centre, double width, double height,
                          int front_material, int back_material, int alpha_texture) {
  Primitive p;
  p.kind = PrimitiveKind::kQuad;
  p.object = object;
  p.centre = centre;
  p.half = {0.5 * width, 0.5 * height, 0};
  p.u_axis = {1, 0, 0};
  p.v_axis = {0, 1, 0};
  p.normal = {0, 0, -1};
  p.material = {front_material, back_material, 0, 0, 0, 0};
  p.alpha_texture = alpha_texture;
  p.bound_radius = 0.5 * std::hypot(width, height);
  primitives.push_back(p);
}

void Scene::AddCylinder(int object, int axis, const Vec3& centre, double radius, double half_length,
                        int side_material, int cap_material) {
  if (axis < 0 || axis > 2) throw std::invalid_argument("Scene::AddCylinder: axis must be 0..2");
  Primitive p;
  p.kind = PrimitiveKind::kCylinder;
  p.object = object;
  p.axis = axis;
  p.centre = centre;
  p.half = {radius, half_length, 0};
  p.material = {side_material, cap_material, 0, 0, 0, 0};
  p.bound_radius = std::hypot(radius, half_length);
  primitives.push_back(p);
}

void Scene::AddEllipsoid(int object, const Vec3& centre, const Vec3& radii, int material) {
  Primitive p;
  p.kind = PrimitiveKind::kEllipsoid;
  p.object = object;
  p.centre = centre;
  p.half = radii;
  p.material = {material, material, material, material, material, material};
  p.bound_radius = std::max({radii.x, radii.y, radii.z});
  primitives.push_back(p);
}

// ---- Intersection -------------------------------------------------------------

double IntersectPrimitive(const Scene& scene, const Primitive& p, const Ray& ray, double t_min,
                          int* part) {
  const Vec3 d = ray.direction();
  const Vec3 oc = ray.origin - p.centre;
  switch (p.kind) {
    case PrimitiveKind::kQuad: {
      const double denom = Dot(d, p.normal);
      if (std::abs(denom) < 1e-12) return kInf;
      const double t = -Dot(oc, p.normal) / denom;
      if (!(t > t_min)) return kInf;
      const Vec3 local = oc + d * t;
      const double u = Dot(local, p.u_axis), v = Dot(local, p.v_axis);
      if (std::abs(u) > p.half.x || std::abs(v) > p.half.y) return kInf;
      if (p.alpha_texture >= 0) {
        const double s = 0.5 + 0.5 * u / p.half.x, tt = 0.5 - 0.5 * v / p.half.y;
        if (scene.textures[p.alpha_texture].Alpha(s, tt) < 0.5) return kInf;
      }
      *part = denom < 0 ? 0 : 1;
      return t;
    }
    case PrimitiveKind::kBox: {
      // Slab method. d.z = 1 always; a or b may be 0.
      const double ia = 1.0 / (d.x != 0 ? d.x : 1e-300), ib = 1.0 / (d.y != 0 ? d.y : 1e-300);
      double tx0 = (-p.half.x - oc.x) * ia, tx1 = (p.half.x - oc.x) * ia;
      double ty0 = (-p.half.y - oc.y) * ib, ty1 = (p.half.y - oc.y) * ib;
      double tz0 = -p.half.z - oc.z, tz1 = p.half.z - oc.z;
      int fx = kMinX, fy = kMinY;
      if (tx0 > tx1) {
        std::swap(tx0, tx1);
        fx = kMaxX;
      }
      if (ty0 > ty1) {
        std::swap(ty0, ty1);
        fy = kMaxY;
      }
      int face = kMinZ;  // d.z > 0: the ray enters through the -z face
      double t_near = tz0;
      if (tx0 > t_near) {
        t_near = tx0;
        face = fx;
      }
      if (ty0 > t_near) {
        t_near = ty0;
        face = fy;
      }
      const double t_far = std::min({tx1, ty1, tz1});
      if (t_far < t_near || !(t_near > t_min)) return kInf;
      *part = face;
      return t_near;
    }
    case PrimitiveKind::kCylinder: {
      const int k = p.axis, i = (k + 1) % 3, j = (k + 2) % 3;
      const double di = d[i], dj = d[j], dk = d[k];
      const double oi = oc[i], oj = oc[j], ok = oc[k];
      const double r = p.half.x, hl = p.half.y;
      double best = kInf;
      int best_part = 0;
      const double A = di * di + dj * dj;
      if (A > 1e-18) {
        const double B = 2.0 * (oi * di + oj * dj);
        const double C = oi * oi + oj * oj - r * r;
        const double disc = B * B - 4.0 * A * C;
        if (disc >= 0) {
          const double t = (-B - std::sqrt(disc)) / (2.0 * A);
          if (t > t_min && std::abs(ok + t * dk) <= hl) best = t;
        }
      }
      if (dk != 0) {
        for (const double cap : {-hl, hl}) {
          const double t = (cap - ok) / dk;
          if (t > t_min && t < best) {
            const double u = oi + t * di, v = oj + t * dj;
            if (u * u + v * v <= r * r) {
              best = t;
              best_part = 1;
            }
          }
        }
      }
      *part = best_part;
      return best;
    }
    case PrimitiveKind::kEllipsoid: {
      const Vec3 o{oc.x / p.half.x, oc.y / p.half.y, oc.z / p.half.z};
      const Vec3 dd{d.x / p.half.x, d.y / p.half.y, d.z / p.half.z};
      const double A = Dot(dd, dd), B = 2.0 * Dot(o, dd), C = Dot(o, o) - 1.0;
      const double disc = B * B - 4.0 * A * C;
      if (disc < 0) return kInf;
      const double t = (-B - std::sqrt(disc)) / (2.0 * A);
      if (!(t > t_min)) return kInf;
      *part = 0;
      return t;
    }
  }
  return kInf;
}

// ---- Silhouettes ----------------------------------------------------------------

namespace {

// Slopes s = lateral/depth of the two tangents from the origin to an
// ellipse centred (p, q) with semi-axes (rp lateral, rq depth): solutions of
// (p - s q)^2 = rp^2 + s^2 rq^2. Requires q > rq.
bool TangentSlopes(double p, double q, double rp, double rq, double* lo, double* hi) {
  const double A = q * q - rq * rq;
  if (!(A > 0)) return false;
  const double disc = q * q * rp * rp + rq * rq * p * p - rp * rp * rq * rq;
  if (!(disc >= 0)) return false;
  const double root = std::sqrt(disc);
  *lo = (p * q - root) / A;
  *hi = (p * q + root) / A;
  return true;
}

// Range of v / z for v in [v0, v1], z in [z0, z1] (independent, z0 > 0).
void RatioRange(double v0, double v1, double z0, double z1, double* lo, double* hi) {
  *hi = v1 > 0 ? v1 / z0 : v1 / z1;
  *lo = v0 < 0 ? v0 / z0 : v0 / z1;
}

}  // namespace

bool PrimitiveRayBounds(const Primitive& p, const Vec3& origin, double* a_min, double* a_max,
                        double* b_min, double* b_max) {
  constexpr double kMinDepth = 1e-6;
  const Vec3 c = p.centre - origin;
  auto corners = [&](const Vec3* pts, int n) {
    *a_min = *b_min = kInf;
    *a_max = *b_max = -kInf;
    for (int i = 0; i < n; ++i) {
      if (!(pts[i].z > kMinDepth)) return false;
      const double a = pts[i].x / pts[i].z, b = pts[i].y / pts[i].z;
      *a_min = std::min(*a_min, a);
      *a_max = std::max(*a_max, a);
      *b_min = std::min(*b_min, b);
      *b_max = std::max(*b_max, b);
    }
    return true;
  };
  switch (p.kind) {
    case PrimitiveKind::kQuad: {
      const Vec3 u = p.u_axis * p.half.x, v = p.v_axis * p.half.y;
      const Vec3 pts[4] = {c - u - v, c + u - v, c + u + v, c - u + v};
      return corners(pts, 4);
    }
    case PrimitiveKind::kBox: {
      Vec3 pts[8];
      for (int i = 0; i < 8; ++i)
        pts[i] = {c.x + ((i & 1) ? p.half.x : -p.half.x), c.y + ((i & 2) ? p.half.y : -p.half.y),
                  c.z + ((i & 4) ? p.half.z : -p.half.z)};
      return corners(pts, 8);
    }
    case PrimitiveKind::kCylinder: {
      const double r = p.half.x, hl = p.half.y;
      if (p.axis == 1) {  // vertical: a from the circle's tangents, b from the ends
        if (!(c.z - r > kMinDepth)) return false;
        if (!TangentSlopes(c.x, c.z, r, r, a_min, a_max)) return false;
        RatioRange(c.y - hl, c.y + hl, c.z - r, c.z + r, b_min, b_max);
        return true;
      }
      if (p.axis == 0) {  // along x (wheels): b from the circle, a from the ends
        if (!(c.z - r > kMinDepth)) return false;
        if (!TangentSlopes(c.y, c.z, r, r, b_min, b_max)) return false;
        RatioRange(c.x - hl, c.x + hl, c.z - r, c.z + r, a_min, a_max);
        return true;
      }
      // along z: a and b each from a lateral interval over the depth range
      if (!(c.z - hl > kMinDepth)) return false;
      RatioRange(c.x - r, c.x + r, c.z - hl, c.z + hl, a_min, a_max);
      RatioRange(c.y - r, c.y + r, c.z - hl, c.z + hl, b_min, b_max);
      return true;
    }
    case PrimitiveKind::kEllipsoid: {
      if (!(c.z - p.half.z > kMinDepth)) return false;
      return TangentSlopes(c.x, c.z, p.half.x, p.half.z, a_min, a_max) &&
             TangentSlopes(c.y, c.z, p.half.y, p.half.z, b_min, b_max);
    }
  }
  return false;
}

// ---- Shading ------------------------------------------------------------------

Colour ShadePrimitive(const Scene& scene, const Primitive& p, int part, const Ray& ray, double t,
                      double sample_angle_rad) {
  const Vec3 d = ray.direction();
  const Vec3 point = ray.origin + d * t;
  const Vec3 local = point - p.centre;
  const double footprint_m = t * Norm(d) * sample_angle_rad;
  Vec3 normal;
  double s = 0, v = 0;           // surface coordinates, metres
  double tex_s = 0, tex_t = 0;   // texture coordinates (quads)
  double v_norm = 0;             // -1..1 across the quad's height (glass gradient)
  int material_index = p.material[0];
  switch (p.kind) {
    case PrimitiveKind::kQuad: {
      s = Dot(local, p.u_axis);
      v = Dot(local, p.v_axis);
      tex_s = 0.5 + 0.5 * s / p.half.x;
      tex_t = 0.5 - 0.5 * v / p.half.y;
      v_norm = v / p.half.y;
      normal = part == 0 ? p.normal : p.normal * -1.0;
      material_index = p.material[part == 0 ? 0 : 1];
      break;
    }
    case PrimitiveKind::kBox: {
      material_index = p.material[part];
      switch (part) {
        case kMinX: normal = {-1, 0, 0}; s = point.z; v = point.y; break;
        case kMaxX: normal = {1, 0, 0}; s = point.z; v = point.y; break;
        case kMinY: normal = {0, -1, 0}; s = point.x; v = point.z; break;
        case kMaxY: normal = {0, 1, 0}; s = point.x; v = point.z; break;
        case kMinZ: normal = {0, 0, -1}; s = point.x; v = point.y; break;
        default: normal = {0, 0, 1}; s = point.x; v = point.y; break;
      }
      break;
    }
    case PrimitiveKind::kCylinder: {
      const int k = p.axis, i = (k + 1) % 3, j = (k + 2) % 3;
      double n[3] = {0, 0, 0};
      if (part == 0) {
        n[i] = local[i] / p.half.x;
        n[j] = local[j] / p.half.x;
        s = std::atan2(local[i], local[j]) * p.half.x;
        v = local[k];
      } else {
        n[k] = local[k] > 0 ? 1.0 : -1.0;
        s = local[i];
        v = local[j];
        material_index = p.material[1];
      }
      normal = {n[0], n[1], n[2]};
      break;
    }
    case PrimitiveKind::kEllipsoid: {
      normal = Normalized(Vec3(local.x / (p.half.x * p.half.x), local.y / (p.half.y * p.half.y),
                               local.z / (p.half.z * p.half.z)));
      s = point.x + point.z;
      v = point.y;
      break;
    }
  }
  const Material& m = scene.materials[material_index];
  Colour albedo;
  double light;
  switch (m.kind) {
    case MaterialKind::kTextured: {
      const MipTexture& tex = scene.textures[m.texture];
      const double texels = footprint_m / (2.0 * p.half.x) * tex.width();
      albedo = tex.Sample(tex_s, tex_t, texels) * Grime(m, s, v, footprint_m);
      break;
    }
    case MaterialKind::kBark: {
      const double inv = 1.0 / m.noise_scale_m;
      const double n =
          Fbm2(s * inv * 4.0, v * inv * 0.5, 3, m.seed, footprint_m * inv * 4.0);
      albedo = m.albedo * (1.0 + m.noise_amplitude * (2.0 * n - 1.0));
      break;
    }
    case MaterialKind::kFoliage: {
      const double inv = 1.0 / m.noise_scale_m;
      const double n = Fbm3(point.x * inv, point.y * inv, point.z * inv, 4, m.seed, footprint_m * inv);
      albedo = Lerp(m.albedo2, m.albedo, SmoothStep(0.32, 0.68, n));
      break;
    }
    case MaterialKind::kFacade:
      albedo = FacadeAlbedo(m, s, v, footprint_m);
      break;
    case MaterialKind::kGlass:
      albedo = Lerp(m.albedo2, m.albedo, 0.5 + 0.5 * v_norm) * Grime(m, s, v, footprint_m);
      break;
    case MaterialKind::kPaint:
    default:
      albedo = m.albedo * Grime(m, s, v, footprint_m);
      break;
  }
  // Light the side that faces the camera (quads are two-sided).
  if (Dot(normal, d) > 0) normal = normal * -1.0;
  if (m.kind == MaterialKind::kFoliage) {
    // Wrapped lighting: light scatters through leaves.
    const double sun = 0.5 + 0.5 * Dot(normal, scene.sun_direction);
    light = scene.ambient * (0.8 + 0.2 * normal.y) + scene.diffuse * 0.8 * sun;
  } else {
    light = Light(scene, normal);
  }
  Colour c = albedo * (light + m.emission);
  return ApplyHaze(scene, c, t * Norm(d));
}

double EnvironmentDepth(const Scene& scene, const Ray& ray) {
  if (scene.environment == Environment::kLab) {
    double t = scene.lab_wall_z_m - ray.origin.z;
    if (ray.b < 0) t = std::min(t, -ray.origin.y / ray.b);
    if (ray.b > 0) t = std::min(t, (scene.lab_ceiling_y_m - ray.origin.y) / ray.b);
    return t;
  }
  double t = scene.backdrop_z_m - ray.origin.z;
  if (ray.b < 0) t = std::min(t, -ray.origin.y / ray.b);
  return t;
}

Colour ApplyHaze(const Scene& scene, const Colour& c, double distance_m) {
  if (scene.environment != Environment::kOutdoor || distance_m < 30.0) return c;
  const double f = 0.75 * (1.0 - std::exp(-(distance_m - 30.0) / 1400.0));
  return Lerp(c, kHorizon, f);
}

Colour ShadeEnvironment(const Scene& scene, const Ray& ray, double sample_angle_rad,
                        double* depth_out) {
  const Vec3 d = ray.direction();
  const double len = Norm(d);
  if (scene.environment == Environment::kLab) {
    const double t_wall = scene.lab_wall_z_m - ray.origin.z;
    double t = t_wall;
    int surface = 1;
    if (ray.b < 0) {
      const double tf = -ray.origin.y / ray.b;
      if (tf < t) {
        t = tf;
        surface = 0;
      }
    } else if (ray.b > 0) {
      const double tc = (scene.lab_ceiling_y_m - ray.origin.y) / ray.b;
      if (tc < t) {
        t = tc;
        surface = 2;
      }
    }
    if (!(t > 0)) t = 1e-3;
    *depth_out = t;
    const Vec3 p = ray.origin + d * t;
    const double cos_incidence =
        surface == 1 ? 1.0 / len : std::abs(ray.b) / len;
    const double fp = t * len * sample_angle_rad / std::sqrt(std::max(cos_incidence, 0.02));
    Vec3 n = surface == 0 ? Vec3(0, 1, 0) : (surface == 1 ? Vec3(0, 0, -1) : Vec3(0, -1, 0));
    const Colour albedo = surface == 1 ? LabAlbedo(scene, 1, p.x, p.y, fp)
                                       : LabAlbedo(scene, surface, p.x, p.z, fp);
    // The ceiling carries the room's lights and the light bounced off the
    // floor: lit evenly rather than by the (overhead) key light.
    return albedo * (surface == 2 ? 0.9 : Light(scene, n));
  }

  const double t_back = scene.backdrop_z_m - ray.origin.z;
  if (ray.b < 0) {
    const double tg = -ray.origin.y / ray.b;
    if (tg < t_back) {
      *depth_out = tg;
      const double x = ray.origin.x + ray.a * tg, z = ray.origin.z + tg;
      const double cos_incidence = -ray.b / len;
      const double across = tg * len * sample_angle_rad;
      const double along = across / std::max(cos_incidence, 0.01);
      const Colour albedo = GroundAlbedo(scene, x, z, across, along);
      return ApplyHaze(scene, albedo * Light(scene, {0, 1, 0}), tg * len);
    }
  }
  const double x = ray.origin.x + ray.a * t_back;
  const double y = ray.origin.y + ray.b * t_back;
  if (y < BackdropHeight(scene, x)) {
    *depth_out = t_back;
    const double fp = t_back * len * sample_angle_rad;
    const double n = Fbm2(x / 9.0, y / 9.0, 3, scene.seed + 203, fp / 9.0);
    const double top = SmoothStep(6.0, 14.0, y);  // trees above, hill meadows below
    const Colour base = Lerp(kFarHills, kFarTrees, top) * (0.75 + 0.5 * n);
    return Lerp(base, kHorizon, 0.5);
  }
  *depth_out = std::numeric_limits<double>::infinity();
  return SkyColour(scene, ray, sample_angle_rad);
}

}  // namespace raven::sim
