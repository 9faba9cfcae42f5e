// The simulator's scene: analytic primitives with procedural materials,
// grouped into the objects that ground truth reports, plus an analytic
// environment (textured ground plane with the road, sky and a distant
// tree-line band; or the cross-hair lab of thesis 4.5).
//
// World frame: x right (across the road), y up (ground at y = 0), z along
// the road, metres. The rig never rotates (it drives straight along +z), so
// a rig-frame point is the world point minus the rig's position in the
// world: the right camera's optical centre (CONTRACT's origin).
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace raven::sim {

struct Vec3 {
  double x = 0, y = 0, z = 0;
  Vec3() = default;
  constexpr Vec3(double x_, double y_, double z_) : x(x_), y(y_), z(z_) {}
  Vec3 operator+(const Vec3& o) const { return {x + o.x, y + o.y, z + o.z}; }
  Vec3 operator-(const Vec3& o) const { return {x - o.x, y - o.y, z - o.z}; }
  Vec3 operator*(double s) const { return {x * s, y * s, z * s}; }
  Vec3 operator*(const Vec3& o) const { return {x * o.x, y * o.y, z * o.z}; }  // per component
  Vec3& operator+=(const Vec3& o) {
    x += o.x;
    y += o.y;
    z += o.z;
    return *this;
  }
  double operator[](int i) const { return i == 0 ? x : (i == 1 ? y : z); }
};
inline double Dot(const Vec3& a, const Vec3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline double Norm(const Vec3& a) { return std::sqrt(Dot(a, a)); }
inline Vec3 Normalized(const Vec3& a) { return a * (1.0 / Norm(a)); }
inline Vec3 Lerp(const Vec3& a, const Vec3& b, double t) { return a + (b - a) * t; }

// Colours are BGR (OpenCV's order) reflectances or radiances in [0, 1].
using Colour = Vec3;
inline constexpr Colour Bgr(int b, int g, int r) { return {b / 255.0, g / 255.0, r / 255.0}; }

// A BGRA texture as a premultiplied-alpha float mip pyramid: the sign faces.
class MipTexture {
 public:
  // bgra: CV_8UC4, square or not, alpha 0 outside the shape.
  explicit MipTexture(const cv::Mat& bgra);
  // Bilinear alpha of the full-resolution level at texture coordinates
  // (s right, t down, both 0..1 across the image): the exact shape mask.
  double Alpha(double s, double t) const;
  // Bilinear colour (un-premultiplied) from the mip level whose texel is
  // about `footprint_texels` full-resolution texels: far signs are filtered,
  // not aliased.
  Colour Sample(double s, double t, double footprint_texels) const;
  int width() const { return levels_.front().cols; }

 private:
  std::vector<cv::Mat> levels_;  // CV_32FC4 premultiplied (b*a, g*a, r*a, a)
};

enum class MaterialKind : uint8_t {
  kPaint,     // albedo modulated by fine "grime" noise
  kTextured,  // a MipTexture (sign faces, licence plate), with grime
  kBark,      // vertical streaks (tree trunks, wooden poles)
  kFoliage,   // 3-D noise between albedo2 (shadowed) and albedo (lit leaves)
  kFacade,    // wall with a grid of windows (albedo2 = glass)
  kGlass,     // dark glass reflecting a gradient of the sky
};

struct Material {
  MaterialKind kind = MaterialKind::kPaint;
  Colour albedo{0.5, 0.5, 0.5};  // base reflectance, BGR 0..1
  Colour albedo2{0.2, 0.2, 0.2}; // secondary colour (foliage shadow, window glass)
  double noise_amplitude = 0.05; // relative albedo modulation (grime, grain)
  double noise_scale_m = 0.15;   // size of the largest noise features, metres
  double emission = 0.0;         // self-lit fraction of albedo (tail lights)
  int texture = -1;              // kTextured: index into Scene::textures
  uint32_t seed = 0;             // noise seed
  // kFacade: window grid on the face (metres).
  double cell_w_m = 3.2, cell_h_m = 3.0, window_w_m = 1.3, window_h_m = 1.5;
};

enum class PrimitiveKind : uint8_t { kQuad, kBox, kCylinder, kEllipsoid };

// Box and cylinder face indices into Primitive::material.
enum BoxFace : int { kMinX = 0, kMaxX, kMinY, kMaxY, kMinZ, kMaxZ };

struct Primitive {
  PrimitiveKind kind = PrimitiveKind::kBox;
  int object = -1;  // index into Scene::objects; -1 = scenery without truth
  Vec3 centre;      // centre of the primitive, world metres
  // Box: half extents. Ellipsoid: radii. Quad: (half width along u_axis,
  // half height along v_axis, unused). Cylinder: (radius, half length, unused).
  Vec3 half;
  Vec3 u_axis{1, 0, 0}, v_axis{0, 1, 0}, normal{0, 0, -1};  // quad only; normal = front side
  int axis = 1;     // cylinder axis: 0 = x, 1 = y (vertical), 2 = z
  // Materials: box faces by BoxFace; quad [0] front, [1] back; cylinder [0]
  // side, [1] caps; ellipsoid [0].
  std::array<int, 6> material{0, 0, 0, 0, 0, 0};
  int alpha_texture = -1;  // quad: texture whose alpha cuts the shape out (sign plates)
  double bound_radius = 0; // bounding sphere about centre, for tile culling
};

// An object that ground truth reports (a sign, the SUV, a tree, ...).
struct SceneObject {
  std::string id;      // unique across the sequence ("stop-1", "suv-1", "tree-7")
  std::string label;   // CONTRACT label: library sign, vehicle, pole, building, tree, crosshair
  bool target = false; // a sign or vehicle (what the thesis detects and ranges)
  bool in_truth = true;  // false for props that truth never lists (the cross-hair card)
  int frame = -1;      // -1: in every frame; otherwise only in this frame
  // The analytic front rectangle, world frame: what position_m and size_m
  // describe for a fully visible object (sign plate bounds, SUV rear face
  // with wheels to the ground, tree crown + trunk silhouette, ...).
  double x0 = 0, x1 = 0, y0 = 0, y1 = 0;
  double z_front = 0;  // world z of the front (rig-facing) face: the reference depth
};

enum class Environment : uint8_t {
  kOutdoor,  // ground with a two-lane road along +z, sky, a distant tree line
  kLab,      // floor, a white wall and a ceiling (thesis 4.5, Figure 4.11)
};

// A soft contact shadow on the ground (under the SUV): without shadows a
// parked car looks like it floats.
struct GroundShadow {
  double cx = 0, cz = 0;  // centre on the ground, world metres
  double rx = 1, rz = 1;  // half extents, metres
  double darkness = 0.5;  // 0 none .. 1 black at the centre
};

struct Scene {
  Environment environment = Environment::kOutdoor;
  std::vector<SceneObject> objects;
  std::vector<Primitive> primitives;
  std::vector<Material> materials;
  std::vector<MipTexture> textures;
  std::vector<GroundShadow> shadows;
  uint32_t seed = 1;  // environment noise seed

  // Lighting: Lambert with a sun plus a sky-dome ambient, so faces of
  // different orientation differ in brightness.
  Vec3 sun_direction = Normalized(Vec3(0.45, 0.8, -0.5));  // towards the sun
  double ambient = 0.42;  // light from the sky dome (fraction of full)
  double diffuse = 0.62;  // sun light on a face that looks straight at it

  // Outdoor road (world x across, centred on x = 0).
  double lane_width_m = 3.5;      // two lanes, centre line at x = 0
  double shoulder_width_m = 0.8;  // gravel beyond the edge lines
  double backdrop_z_m = 400.0;    // distance of the tree-line/hills band
  // Lab.
  double lab_wall_z_m = 6.0;      // the white wall, world z
  double lab_ceiling_y_m = 3.0;   // ceiling height
  // Tabulated profile of the far band (filled by PrepareEnvironment; the
  // exact function is used where it is empty or out of range).
  std::vector<float> backdrop_profile;
  double backdrop_profile_x0_m = 0, backdrop_profile_step_m = 1;

  // Precomputes environment tables; call after setting environment and seed.
  void PrepareEnvironment();

  int AddMaterial(const Material& m) {
    materials.push_back(m);
    return static_cast<int>(materials.size()) - 1;
  }
  int AddObject(const SceneObject& o) {
    objects.push_back(o);
    return static_cast<int>(objects.size()) - 1;
  }
  // Primitive builders (bounding radii are filled in).
  void AddBox(int object, const Vec3& min, const Vec3& max, const std::array<int, 6>& materials);
  void AddBox(int object, const Vec3& min, const Vec3& max, int material) {
    AddBox(object, min, max, {material, material, material, material, material, material});
  }
  // A quad facing -z (towards the approaching rig) centred at `centre`.
  void AddFacingQuad(int object, const Vec3& centre, double width, double height, int front_material,
                     int back_material, int alpha_texture = -1);
  void AddCylinder(int object, int axis, const Vec3& centre, double radius, double half_length,
                   int side_material, int cap_material);
  void AddEllipsoid(int object, const Vec3& centre, const Vec3& radii, int material);
};

// ---- Tracing (used by the renderer; exposed for tests) ----------------

// A ray o + t d with d = (a, b, 1) in world axes: t is the depth along z.
struct Ray {
  Vec3 origin;
  double a = 0, b = 0;  // direction (a, b, 1)
  Vec3 direction() const { return {a, b, 1.0}; }
};

// Smallest t > t_min at which the ray enters the primitive (alpha-masked
// quads: only where the mask is opaque), or +infinity. part: which face.
double IntersectPrimitive(const Scene& scene, const Primitive& p, const Ray& ray, double t_min,
                          int* part);

// Radiance (BGR, 0..1) of a primitive hit at depth t. sample_angle_rad: the
// angular size of one render sample, for texture filtering.
Colour ShadePrimitive(const Scene& scene, const Primitive& p, int part, const Ray& ray, double t,
                      double sample_angle_rad);

// The environment behind all primitives: ground (or lab floor), sky, far
// band, walls. depth_out: its depth t (infinity for the sky).
Colour ShadeEnvironment(const Scene& scene, const Ray& ray, double sample_angle_rad,
                        double* depth_out);

// The primitive's exact silhouette bounds in ray space as seen from
// `origin`: the ranges of a = dx/dz and b = dy/dz over all its points
// (d = point - origin). Linear-fractional maps take their extremes at the
// vertices of boxes and quads; cylinders and ellipsoids use their tangent
// planes through the viewpoint. Alpha masks are ignored (the canvas
// counts). False when part of the primitive is not in front (dz <= 1e-6).
bool PrimitiveRayBounds(const Primitive& p, const Vec3& origin, double* a_min, double* a_max,
                        double* b_min, double* b_max);

// Depth t of the environment surface the ray meets first (ground or
// floor, lab wall or ceiling, the far band's plane): primitives behind it
// are hidden. Cheap; no shading.
double EnvironmentDepth(const Scene& scene, const Ray& ray);

// Haze towards the horizon colour with distance (outdoor only).
Colour ApplyHaze(const Scene& scene, const Colour& c, double distance_m);

}  // namespace raven::sim
