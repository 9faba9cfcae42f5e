// The two scenes of the simulator. Both are built from one std::mt19937_64
// seeded from options.seed, so a seed fixes every placement and texture.
#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

#include "raven/sim/noise.h"
#include "raven/sim/scenario.h"
#include "raven/sim/sign_drawing.h"

namespace raven::sim {
namespace {

// Footprints already taken on the ground (world x/z rectangles), so that
// clutter does not grow through signs, buildings or the road.
struct Footprints {
  struct Rect {
    double x0, x1, z0, z1;
  };
  std::vector<Rect> rects;
  bool Free(double x0, double x1, double z0, double z1) const {
    for (const Rect& r : rects)
      if (x0 < r.x1 && x1 > r.x0 && z0 < r.z1 && z1 > r.z0) return false;
    return true;
  }
  void Take(double x0, double x1, double z0, double z1) { rects.push_back({x0, x1, z0, z1}); }
};

class DriveBuilder {
 public:
  DriveBuilder(const SimulationOptions& options, Scene* scene)
      : options_(options), scene_(*scene), rng_(DeriveSeed(options.seed, 1)) {}

  void Build() {
    scene_.environment = Environment::kOutdoor;
    scene_.seed = Seed32();
    // Keep the road and its shoulders free of clutter.
    const double verge = scene_.lane_width_m + scene_.shoulder_width_m + 1.8;
    taken_.Take(-verge, verge, -1e9, 1e9);
    AddSuv();
    AddSigns();
    AddTelephonePoles();
    AddBuildings();
    AddTrees();
  }

 private:
  uint32_t Seed32() { return static_cast<uint32_t>(rng_() >> 32); }
  double U(double lo, double hi) { return UniformRange(rng_, lo, hi); }

  Material Paint(const Colour& albedo, double noise, double scale) {
    Material m;
    m.kind = MaterialKind::kPaint;
    m.albedo = albedo;
    m.noise_amplitude = noise;
    m.noise_scale_m = scale;
    m.seed = Seed32();
    return m;
  }
  int AddPaint(const Colour& albedo, double noise = 0.06, double scale = 0.15) {
    return scene_.AddMaterial(Paint(albedo, noise, scale));
  }

  // Sign textures: enough texels that the closest sign (about 3 m away) is
  // not blurred by the texture itself.
  int SignTexturePx() const {
    const double fx = 0.5 * options_.width / std::tan(0.5 * options_.right_lens.hfov_deg * M_PI / 180.0);
    const double needed = 2.0 * fx * 0.75 / 3.0 * options_.aa;
    int px = 128;
    while (px < needed && px < 1024) px *= 2;
    return px;
  }

  void AddSuv() {
    // A mid-size SUV (1.9 m wide, 1.8 m high, 4.8 m long) parked in the
    // rig's lane, seen from behind. The rear is nearly one plane (hatch
    // glass flush with the tailgate, bumper and lamps proud by 2-3 cm) so
    // that its reference depth is well defined.
    const double zs = kDriveSuvRearZ;
    const double cx = kDriveLaneCentreX + U(-0.15, 0.15);
    SceneObject o;
    o.id = "suv-1";
    o.label = "vehicle";
    o.target = true;
    o.x0 = cx - 0.97;
    o.x1 = cx + 0.97;
    o.y0 = 0.0;
    o.y1 = 1.80;
    o.z_front = zs;
    const int obj = scene_.AddObject(o);

    const int paint = AddPaint(Bgr(128, 84, 56), 0.07, 0.12);   // dark blue metallic
    const int trim = AddPaint(Bgr(38, 38, 40), 0.08, 0.1);      // black plastic
    const int rubber = AddPaint(Bgr(24, 24, 26), 0.1, 0.05);
    const int hub = AddPaint(Bgr(150, 150, 152), 0.08, 0.05);
    Material lamp = Paint(Bgr(30, 30, 200), 0.05, 0.05);
    lamp.emission = 0.35;  // tail lights glow a little
    const int lamp_m = scene_.AddMaterial(lamp);
    Material glass;
    glass.kind = MaterialKind::kGlass;
    glass.albedo = Bgr(118, 104, 92);   // sky reflected at the top of the glass
    glass.albedo2 = Bgr(46, 40, 36);    // dark interior below
    glass.noise_amplitude = 0.05;
    glass.noise_scale_m = 0.2;
    glass.seed = Seed32();
    const int glass_m = scene_.AddMaterial(glass);

    // Body (lower), cabin (upper, slightly narrower), bumper, lamps, glass.
    scene_.AddBox(obj, {cx - 0.95, 0.42, zs}, {cx + 0.95, 1.12, zs + 4.8}, paint);
    scene_.AddBox(obj, {cx - 0.86, 1.12, zs + 0.02}, {cx + 0.86, 1.80, zs + 3.7}, paint);
    scene_.AddBox(obj, {cx - 0.97, 0.30, zs - 0.03}, {cx + 0.97, 0.56, zs + 0.35}, trim);
    scene_.AddBox(obj, {cx - 0.93, 0.74, zs - 0.02}, {cx - 0.70, 1.06, zs + 0.1}, lamp_m);
    scene_.AddBox(obj, {cx + 0.70, 0.74, zs - 0.02}, {cx + 0.93, 1.06, zs + 0.1}, lamp_m);
    scene_.AddFacingQuad(obj, {cx, 1.46, zs + 0.018}, 1.44, 0.54, glass_m, glass_m);
    // Roof rails and a dark strip under the glass give the rear more structure.
    scene_.AddBox(obj, {cx - 0.80, 1.80, zs + 0.3}, {cx - 0.72, 1.84, zs + 3.4}, trim);
    scene_.AddBox(obj, {cx + 0.72, 1.80, zs + 0.3}, {cx + 0.80, 1.84, zs + 3.4}, trim);
    // Licence plate.
    Material plate;
    plate.kind = MaterialKind::kTextured;
    plate.texture = AddPlateTexture();
    plate.noise_amplitude = 0.03;
    plate.noise_scale_m = 0.1;
    plate.seed = Seed32();
    scene_.AddFacingQuad(obj, {cx, 0.66, zs - 0.004}, 0.32, 0.16, scene_.AddMaterial(plate), trim);
    // Wheels: 0.74 m tyres, axles 0.9 m and 3.9 m ahead of the rear face.
    for (const double wz : {zs + 0.9, zs + 3.9})
      for (const double side : {-1.0, 1.0})
        scene_.AddCylinder(obj, 0, {cx + side * 0.82, 0.37, wz}, 0.37, 0.12, rubber, hub);
    scene_.shadows.push_back({cx, zs + 2.4, 1.2, 2.9, 0.6});
    taken_.Take(cx - 1.5, cx + 1.5, zs - 1, zs + 6);
  }

  int AddPlateTexture() {
    cv::Mat plate(64, 128, CV_8UC4, cv::Scalar(235, 238, 240, 255));
    cv::rectangle(plate, {2, 2}, {125, 61}, cv::Scalar(60, 40, 30, 255), 2, cv::LINE_AA);
    // Fit the legend inside the border.
    const std::string legend = "RVN 2000";
    int baseline = 0;
    const cv::Size unit = cv::getTextSize(legend, cv::FONT_HERSHEY_SIMPLEX, 1.0, 3, &baseline);
    const double scale = std::min(108.0 / unit.width, 34.0 / unit.height);
    const cv::Size text = cv::getTextSize(legend, cv::FONT_HERSHEY_SIMPLEX, scale, 3, &baseline);
    cv::putText(plate, legend, {(128 - text.width) / 2, (64 + text.height) / 2},
                cv::FONT_HERSHEY_SIMPLEX, scale, cv::Scalar(60, 40, 30, 255), 3, cv::LINE_AA);
    scene_.textures.emplace_back(plate);
    return static_cast<int>(scene_.textures.size()) - 1;
  }

  void AddSigns() {
    // The five library signs on posts along both roadsides, staggered in
    // distance so that each approaches from far (dz: metres from the SUV's
    // rear face; side +1 = right).
    struct Placement {
      const char* label;
      double side, dz, jitter;
    };
    const Placement placements[] = {
        {"merge-left", +1, -30, 1.5}, {"yield", -1, -18, 1.5},       {"crosswalk", +1, -10, 1.5},
        {"stop", +1, +2, 0.5},        {"do-not-enter", -1, +8, 1.5},
    };
    const int tex_px = SignTexturePx();
    const int metal = AddPaint(Bgr(150, 152, 150), 0.08, 0.1);
    const int post_m = AddPaint(Bgr(140, 142, 140), 0.1, 0.08);
    int post_count = 0;
    for (const Placement& pl : placements) {
      const std::string label = pl.label;
      const SignSize size = SignDimensions(label);
      const double canvas = std::max(size.width_m, size.height_m);
      const double x = pl.side * (scene_.lane_width_m + 1.8 + U(-0.25, 0.25));
      const double z = kDriveSuvRearZ + pl.dz + U(-pl.jitter, pl.jitter);
      const double yc = 2.1 + U(-0.05, 0.05);

      scene_.textures.emplace_back(DrawSign(label, tex_px));
      Material face;
      face.kind = MaterialKind::kTextured;
      face.texture = static_cast<int>(scene_.textures.size()) - 1;
      face.noise_amplitude = 0.04;  // weathering: also gives stereo some texture
      face.noise_scale_m = 0.08;
      face.seed = Seed32();
      const int face_m = scene_.AddMaterial(face);

      SceneObject o;
      o.id = label + "-1";
      o.label = label;
      o.target = true;
      o.x0 = x - 0.5 * size.width_m;
      o.x1 = x + 0.5 * size.width_m;
      o.y0 = yc - 0.5 * size.height_m;
      o.y1 = yc + 0.5 * size.height_m;
      o.z_front = z;
      const int obj = scene_.AddObject(o);
      scene_.AddFacingQuad(obj, {x, yc, z}, canvas, canvas, face_m, metal, face.texture);

      // The post: its own object (a pole), behind the plate.
      constexpr double kPostR = 0.035;
      const double post_z = z + 0.045;
      const double post_top = yc + 0.2;
      SceneObject post;
      post.id = "signpost-" + std::to_string(++post_count);
      post.label = "pole";
      post.x0 = x - kPostR;
      post.x1 = x + kPostR;
      post.y0 = 0.0;
      post.y1 = post_top;
      post.z_front = post_z - kPostR;
      const int post_obj = scene_.AddObject(post);
      scene_.AddCylinder(post_obj, 1, {x, 0.5 * post_top, post_z}, kPostR, 0.5 * post_top, post_m,
                         post_m);
      taken_.Take(x - 1.2, x + 1.2, z - 2.5, z + 1.0);
    }
    // Clutter right behind two targets, as in the thesis's drives: a tree
    // behind the stop sign and a telephone pole by the yield sign.
    const Placement* stop = &placements[3];
    AddTree(stop->side * 9.2, kDriveSuvRearZ + stop->dz + 5.0, /*conifer=*/false, 2.4);
    AddPole(-6.9, kDriveSuvRearZ - 18 + 2.5);
  }

  void AddPole(double x, double z) {
    constexpr double kHeight = 9.5, kRadius = 0.14;
    SceneObject o;
    o.id = "pole-" + std::to_string(++poles_);
    o.label = "pole";
    o.x0 = x - 1.1;
    o.x1 = x + 1.1;
    o.y0 = 0.0;
    o.y1 = kHeight;
    o.z_front = z - kRadius;
    const int obj = scene_.AddObject(o);
    Material wood = Paint(Bgr(64, 80, 96), 0.25, 0.4);
    wood.kind = MaterialKind::kBark;
    const int wood_m = scene_.AddMaterial(wood);
    const int insulator = AddPaint(Bgr(200, 205, 205), 0.05, 0.05);
    scene_.AddCylinder(obj, 1, {x, 0.5 * kHeight, z}, kRadius, 0.5 * kHeight, wood_m, wood_m);
    scene_.AddBox(obj, {x - 1.1, 8.6, z - 0.05}, {x + 1.1, 8.72, z + 0.05}, wood_m);
    for (const double ix : {-0.95, -0.45, 0.45, 0.95})
      scene_.AddCylinder(obj, 1, {x + ix, 8.8, z}, 0.04, 0.08, insulator, insulator);
    taken_.Take(x - 0.6, x + 0.6, z - 0.6, z + 0.6);
  }

  void AddTelephonePoles() {
    // A pole line down each side of the road.
    for (double z = 28.0 + U(0, 6); z < 430.0; z += 44.0 + U(-4, 4))
      if (taken_.Free(-7.5, -6.3, z - 8, z + 8)) AddPole(-6.9 + U(-0.2, 0.2), z);
    for (double z = 50.0 + U(0, 6); z < 430.0; z += 48.0 + U(-4, 4))
      if (taken_.Free(6.3, 7.5, z - 8, z + 8)) AddPole(7.0 + U(-0.2, 0.2), z);
  }

  void AddBuildings() {
    static const Colour kWalls[] = {Bgr(150, 170, 190), Bgr(90, 100, 150), Bgr(175, 180, 182),
                                    Bgr(120, 140, 165), Bgr(80, 90, 120),  Bgr(160, 150, 140)};
    // Buildings near the targets first (the thesis's clutter), then a
    // scatter along both sides.
    AddBuilding(-14.5 - U(0, 1), kDriveSuvRearZ + 12 + U(0, 2), 12, 14, 9, kWalls[0]);
    AddBuilding(15.5 + U(0, 1), kDriveSuvRearZ - 8 + U(0, 2), 10, 16, 7, kWalls[3]);
    for (const double side : {-1.0, 1.0}) {
      for (double z = 20.0 + U(0, 15); z < 420.0; z += U(20.0, 42.0)) {
        const double w = U(8, 16), depth = U(8, 18), h = U(5, 14);
        const double inner = 16.0 + U(0, 14);
        const double x = side > 0 ? inner + 0.5 * w : -inner - 0.5 * w;
        const Colour wall = kWalls[static_cast<size_t>(U(0, 5.999))];
        AddBuilding(x, z, w, depth, h, wall);
      }
    }
  }

  void AddBuilding(double cx, double z0, double w, double depth, double h, const Colour& wall) {
    const double x0 = cx - 0.5 * w, x1 = cx + 0.5 * w, z1 = z0 + depth;
    if (!taken_.Free(x0 - 1, x1 + 1, z0 - 1, z1 + 1)) return;
    taken_.Take(x0 - 1, x1 + 1, z0 - 1, z1 + 1);
    SceneObject o;
    o.id = "building-" + std::to_string(++buildings_);
    o.label = "building";
    o.x0 = x0;
    o.x1 = x1;
    o.y0 = 0.0;
    o.y1 = h;
    o.z_front = z0;
    const int obj = scene_.AddObject(o);
    Material facade;
    facade.kind = MaterialKind::kFacade;
    facade.albedo = wall * U(0.9, 1.1);
    facade.albedo2 = Bgr(70, 58, 48) * U(0.8, 1.2);
    facade.noise_amplitude = 0.1;
    facade.noise_scale_m = 1.5;
    facade.cell_w_m = U(2.6, 3.8);
    facade.cell_h_m = U(2.8, 3.4);
    facade.window_w_m = facade.cell_w_m * U(0.35, 0.6);
    facade.window_h_m = facade.cell_h_m * U(0.4, 0.55);
    facade.seed = Seed32();
    const int facade_m = scene_.AddMaterial(facade);
    const int roof = AddPaint(Bgr(80, 82, 86), 0.15, 2.0);
    scene_.AddBox(obj, {x0, 0.0, z0}, {x1, h, z1},
                  {facade_m, facade_m, roof, roof, facade_m, facade_m});
  }

  // A deciduous tree (trunk + crown) or a conifer (stacked crowns).
  void AddTree(double x, double z, bool conifer, double crown_r) {
    const double trunk_r = U(0.12, 0.22);
    const double trunk_h = conifer ? U(0.8, 1.4) : U(1.8, 3.0);
    const double ry = conifer ? crown_r * U(1.2, 1.6) : crown_r * U(0.9, 1.3);
    SceneObject o;
    o.id = "tree-" + std::to_string(++trees_);
    o.label = "tree";
    const int bark_base = AddBark();
    Material leaves;
    leaves.kind = MaterialKind::kFoliage;
    const double hue = U(0, 1);
    leaves.albedo = conifer ? Bgr(60, 110, 60) * U(0.85, 1.1)
                            : Lerp(Bgr(50, 150, 95), Bgr(40, 140, 130), hue) * U(0.85, 1.1);
    leaves.albedo2 = leaves.albedo * 0.35;
    leaves.noise_scale_m = conifer ? 0.5 : 0.7;
    leaves.seed = Seed32();
    const int leaves_m = scene_.AddMaterial(leaves);
    double top;
    if (conifer) {
      // Three stacked, narrowing crowns.
      double y = trunk_h + 0.8 * ry;
      double r = crown_r;
      top = 0;
      o.x0 = x - crown_r;
      o.x1 = x + crown_r;
      o.z_front = z - crown_r;
      const int obj = scene_.AddObject(o);
      scene_.AddCylinder(obj, 1, {x, 0.5 * (trunk_h + ry), z}, trunk_r, 0.5 * (trunk_h + ry),
                         bark_base, bark_base);
      for (int i = 0; i < 3; ++i) {
        scene_.AddEllipsoid(obj, {x, y, z}, {r, 0.8 * ry, r}, leaves_m);
        top = y + 0.8 * ry;
        y += 0.9 * ry;
        r *= 0.68;
      }
      scene_.objects[obj].y0 = 0.0;
      scene_.objects[obj].y1 = top;
    } else {
      const double cy = trunk_h + 0.75 * ry;
      top = cy + ry;
      o.x0 = x - crown_r;
      o.x1 = x + crown_r;
      o.y0 = 0.0;
      o.y1 = top;
      o.z_front = z - crown_r;
      const int obj = scene_.AddObject(o);
      scene_.AddCylinder(obj, 1, {x, 0.5 * cy, z}, trunk_r, 0.5 * cy, bark_base, bark_base);
      scene_.AddEllipsoid(obj, {x, cy, z}, {crown_r, ry, crown_r * U(0.85, 1.0)}, leaves_m);
    }
    taken_.Take(x - crown_r, x + crown_r, z - crown_r, z + crown_r);
  }

  int AddBark() {
    Material bark = Paint(Bgr(45, 62, 80) * U(0.8, 1.2), 0.35, 0.3);
    bark.kind = MaterialKind::kBark;
    return scene_.AddMaterial(bark);
  }

  void AddTrees() {
    for (const double side : {-1.0, 1.0}) {
      // Near row along the verge, then a looser far row.
      for (double z = 25.0 + U(0, 6); z < 430.0; z += U(7.0, 15.0)) {
        const double r = U(1.4, 2.8);
        const double x = side * (6.6 + r + U(0, 4.5));
        if (taken_.Free(x - r, x + r, z - r, z + r)) AddTree(x, z, U(0, 1) < 0.3, r);
      }
      for (double z = 25.0 + U(0, 10); z < 430.0; z += U(9.0, 20.0)) {
        const double r = U(1.8, 3.2);
        const double x = side * U(16.0, 40.0);
        if (taken_.Free(x - r, x + r, z - r, z + r)) AddTree(x, z, U(0, 1) < 0.35, r);
      }
    }
  }

  const SimulationOptions& options_;
  Scene& scene_;
  std::mt19937_64 rng_;
  Footprints taken_;
  int poles_ = 0, buildings_ = 0, trees_ = 0;
};

cv::Mat DrawCross(int size_px) {
  // A black cross (two 15%-wide bars) on a transparent square.
  cv::Mat alpha(size_px, size_px, CV_8UC1, cv::Scalar(0));
  const int w = std::max(1, static_cast<int>(std::lround(0.15 * size_px)));
  const int a = (size_px - w) / 2;
  cv::rectangle(alpha, cv::Rect(a, 0, w, size_px), cv::Scalar(255), cv::FILLED);
  cv::rectangle(alpha, cv::Rect(0, a, size_px, w), cv::Scalar(255), cv::FILLED);
  std::vector<cv::Mat> ch = {cv::Mat(alpha.size(), CV_8UC1, cv::Scalar(25)),
                             cv::Mat(alpha.size(), CV_8UC1, cv::Scalar(25)),
                             cv::Mat(alpha.size(), CV_8UC1, cv::Scalar(25)), alpha};
  cv::Mat out;
  cv::merge(ch, out);
  return out;
}

void BuildCrosshairScene(const SimulationOptions& options, Scene* scene) {
  std::mt19937_64 rng(DeriveSeed(options.seed, 2));
  auto seed32 = [&] { return static_cast<uint32_t>(rng() >> 32); };
  Scene& s = *scene;
  s.environment = Environment::kLab;
  s.seed = seed32();
  // Ceiling lights: mostly diffuse, from above and slightly behind the rig.
  s.sun_direction = Normalized(Vec3(0.15, 0.9, -0.4));
  s.ambient = 0.62;
  s.diffuse = 0.4;
  s.lab_wall_z_m = 6.0;
  s.lab_ceiling_y_m = 3.0;
  // Even 160 px cameras see the 0.2 m cross at 1.5 m over ~22 px; 128
  // texels keep its edges sharp at every size we render.
  s.textures.emplace_back(DrawCross(128));
  Material ink;
  ink.albedo = Bgr(28, 28, 30);
  ink.noise_amplitude = 0.03;
  ink.seed = seed32();
  const int ink_m = s.AddMaterial(ink);
  Material paper;
  paper.albedo = Bgr(236, 238, 240);
  paper.noise_amplitude = 0.02;
  paper.noise_scale_m = 0.05;
  paper.seed = seed32();
  const int paper_m = s.AddMaterial(paper);
  Material stand;
  stand.albedo = Bgr(60, 60, 62);
  stand.seed = seed32();
  const int stand_m = s.AddMaterial(stand);
  const Vec3 rig = RigPositionWorld(options, 0);
  for (int f = 0; f < 60; ++f) {
    const CrosshairTarget t = CrosshairTargetForFrame(options, f);
    const Vec3 c = rig + Vec3(t.centre_in_rig_m.x, t.centre_in_rig_m.y, t.centre_in_rig_m.z);
    // The card and its stand: a prop that truth does not list.
    SceneObject card;
    card.id = "card-" + std::to_string(f + 1);
    card.label = "card";
    card.in_truth = false;
    card.frame = f;
    const int card_obj = s.AddObject(card);
    s.AddFacingQuad(card_obj, {c.x, c.y, c.z + 0.003}, kCrosshairCardM, kCrosshairCardM, paper_m,
                    paper_m);
    const double stand_top = c.y - 0.5 * kCrosshairCardM;
    if (stand_top > 0.01)
      s.AddCylinder(card_obj, 1, {c.x, 0.5 * stand_top, c.z + 0.02}, 0.012, 0.5 * stand_top,
                    stand_m, stand_m);
    SceneObject cross;
    cross.id = "crosshair-" + std::to_string(f + 1);
    cross.label = "crosshair";
    cross.target = true;
    cross.frame = f;
    cross.x0 = c.x - 0.5 * kCrosshairExtentM;
    cross.x1 = c.x + 0.5 * kCrosshairExtentM;
    cross.y0 = c.y - 0.5 * kCrosshairExtentM;
    cross.y1 = c.y + 0.5 * kCrosshairExtentM;
    cross.z_front = c.z;
    const int cross_obj = s.AddObject(cross);
    s.AddFacingQuad(cross_obj, c, kCrosshairExtentM, kCrosshairExtentM, ink_m, ink_m, 0);
  }
}

}  // namespace

Scene BuildScene(const SimulationOptions& options) {
  if (const std::string e = options.Check(); !e.empty()) throw std::invalid_argument(e);
  Scene scene;
  if (options.scene == SceneKind::kCrosshair) {
    BuildCrosshairScene(options, &scene);
  } else {
    DriveBuilder(options, &scene).Build();
  }
  scene.PrepareEnvironment();
  return scene;
}

}  // namespace raven::sim
