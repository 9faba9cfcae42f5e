#include "raven/sim/renderer.h"

#include <cmath>
#include <map>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "raven/io/records.h"
#include "raven/sim/scenario.h"
#include "raven/sim/simulate.h"

namespace raven::sim {
namespace {

bool SameImage(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::norm(a, b, cv::NORM_INF) == 0;
}

const TruthObject* FindTruth(const TruthFrame& f, const std::string& id) {
  for (const auto& o : f.objects)
    if (o.id == id) return &o;
  return nullptr;
}

int ObjectIndex(const Scene& scene, const std::string& id) {
  for (size_t i = 0; i < scene.objects.size(); ++i)
    if (scene.objects[i].id == id) return static_cast<int>(i);
  return -1;
}

TEST(DeterminismTest, SameSeedSameBytesDifferentSeedDifferent) {
  SimulationOptions o = ScenarioOptions("raven");  // noise, blur, gains all on
  const RenderedStereoFrame a = RenderStereoFrame(o, 20);
  const RenderedStereoFrame b = RenderStereoFrame(o, 20);
  EXPECT_TRUE(SameImage(a.left, b.left));
  EXPECT_TRUE(SameImage(a.right, b.right));
  EXPECT_TRUE(SameImage(a.right_ids, b.right_ids));
  EXPECT_EQ(ToJson(a.truth).dump(), ToJson(b.truth).dump());

  // A frame renders the same within a sequence as alone.
  Simulator sim(o);
  RenderedStereoFrame c;
  sim.Render(19, &c);
  sim.Render(20, &c);
  EXPECT_TRUE(SameImage(a.left, c.left));
  EXPECT_TRUE(SameImage(a.right, c.right));
  EXPECT_EQ(ToJson(a.truth).dump(), ToJson(c.truth).dump());

  o.seed = 2;
  const RenderedStereoFrame d = RenderStereoFrame(o, 20);
  EXPECT_FALSE(SameImage(a.left, d.left));
  EXPECT_FALSE(SameImage(a.right, d.right));
  // Placement jitter moves the objects too, not just the noise.
  EXPECT_NE(ToJson(a.truth).dump(), ToJson(d.truth).dump());
}

TEST(TruthGeometryTest, IdealRigFullyVisibleSignsAreExact) {
  const SimulationOptions o = ScenarioOptions("ideal");
  Simulator sim(o);
  const double fx = sim.right_camera().intrinsics().fx;
  RenderedStereoFrame f;
  int exact_checked = 0;
  for (const int frame : {5, 20, 35, 50}) {
    sim.Render(frame, &f);
    const Vec3 rig = sim.RigPosition(frame);
    for (const TruthObject& t : f.truth.objects) {
      const int index = ObjectIndex(sim.scene(), t.id);
      ASSERT_GE(index, 0) << t.id;
      const SceneObject& so = sim.scene().objects[index];
      EXPECT_EQ(t.label, so.label);
      // Every listed box lies inside the image and is non-empty.
      EXPECT_GE(t.bbox.x, 0);
      EXPECT_GE(t.bbox.y, 0);
      EXPECT_GE(t.bbox.w, 1);
      EXPECT_GE(t.bbox.h, 1);
      EXPECT_LE(t.bbox.x + t.bbox.w, o.width);
      EXPECT_LE(t.bbox.y + t.bbox.h, o.height);
      EXPECT_GT(t.position_m[2], 0);
      // The ideal rig: disparity is exactly f s / z (eq. 3-19 in pixel form).
      EXPECT_NEAR(t.position_m[2] * t.disparity_px, fx * o.baseline_m, 1e-6 * fx * o.baseline_m)
          << t.id;
      // The box contains the projection of the position. Targets are solid
      // plates and bodies: within the box's pixels. Clutter may have parts
      // thinner than a sample (a far pole): its kept analytic sides may
      // reach up to 2.5 samples beyond what was sampled.
      const auto uv = sim.right_camera().Project({t.position_m[0], t.position_m[1], t.position_m[2]});
      ASSERT_TRUE(uv);
      const double margin = so.target ? 0.5 : 1.0;
      EXPECT_GE(uv->x, t.bbox.x - margin) << t.id;
      EXPECT_LE(uv->x, t.bbox.x + t.bbox.w - 1 + margin) << t.id;
      EXPECT_GE(uv->y, t.bbox.y - margin) << t.id;
      EXPECT_LE(uv->y, t.bbox.y + t.bbox.h - 1 + margin) << t.id;
      // The visible rectangle never exceeds the analytic one.
      EXPECT_LE(t.size_m[0], so.x1 - so.x0 + 1e-9) << t.id;
      EXPECT_LE(t.size_m[1], so.y1 - so.y0 + 1e-9) << t.id;
      // Signs away from the border: the analytic rectangle, exactly.
      const bool away_from_border = t.bbox.x > 1 && t.bbox.y > 1 &&
                                    t.bbox.x + t.bbox.w < o.width - 1 &&
                                    t.bbox.y + t.bbox.h < o.height - 1;
      if (so.target && so.label != "vehicle" && away_from_border && t.bbox.w >= 3) {
        EXPECT_NEAR(t.size_m[0], so.x1 - so.x0, 1e-9) << t.id << " frame " << frame;
        EXPECT_NEAR(t.size_m[1], so.y1 - so.y0, 1e-9) << t.id << " frame " << frame;
        EXPECT_NEAR(t.position_m[0], 0.5 * (so.x0 + so.x1) - rig.x, 1e-9) << t.id;
        EXPECT_NEAR(t.position_m[1], 0.5 * (so.y0 + so.y1) - rig.y, 1e-9) << t.id;
        EXPECT_NEAR(t.position_m[2], so.z_front - rig.z, 1e-9) << t.id;
        ++exact_checked;
      }
    }
  }
  EXPECT_GE(exact_checked, 8);
}

TEST(TruthGeometryTest, IdsBufferAgreesWithBoxesAndHiddenObjectsAreOmitted) {
  const SimulationOptions o = ScenarioOptions("ideal");
  Simulator sim(o);
  RenderedStereoFrame f;
  const int last = o.frames - 1;
  sim.Render(last, &f);
  const Vec3 rig = sim.RigPosition(last);
  std::map<int, const TruthObject*> by_index;
  for (const auto& t : f.truth.objects) by_index[ObjectIndex(sim.scene(), t.id)] = &t;
  // Every pixel's id belongs to a listed object, inside its box.
  for (int y = 0; y < o.height; ++y)
    for (int x = 0; x < o.width; ++x) {
      const int id = f.right_ids.at<int>(y, x);
      if (id < 0) continue;
      ASSERT_TRUE(by_index.count(id)) << "pixel " << x << "," << y;
      const BoxPx& b = by_index[id]->bbox;
      EXPECT_TRUE(x >= b.x && x < b.x + b.w && y >= b.y && y < b.y + b.h);
    }
  // Objects entirely behind the rig are omitted; the passed signs are.
  for (size_t i = 0; i < sim.scene().objects.size(); ++i) {
    double max_z = -1e9;
    for (const Primitive& p : sim.scene().primitives)
      if (p.object == static_cast<int>(i)) max_z = std::max(max_z, p.centre.z + p.bound_radius);
    if (max_z < rig.z) {
      EXPECT_FALSE(by_index.count(static_cast<int>(i))) << sim.scene().objects[i].id;
    }
  }
  EXPECT_EQ(FindTruth(f.truth, "merge-left-1"), nullptr);
  EXPECT_NE(FindTruth(f.truth, "suv-1"), nullptr);
}

// A hand-built scene pins down the truth rules: unoccluded = the analytic
// rectangle exactly; occluded or clipped sides clamp to what is visible.
class TruthRulesTest : public ::testing::Test {
 protected:
  void SetUp() override {
    // A plain lab: floor far below the cameras, wall far behind.
    scene_.environment = Environment::kLab;
    scene_.lab_wall_z_m = 60.0;
    scene_.lab_ceiling_y_m = 2 * kEye;
    Material m;
    m.albedo = {0.8, 0.2, 0.2};
    mat_ = scene_.AddMaterial(m);
    const CameraIntrinsics k = IntrinsicsFromLens(160, 120, LensOptions{});
    left_ = SimCamera(k, Misalignment{}, {-0.5, 0, 0});
    right_ = SimCamera(k, Misalignment{}, {0, 0, 0});
    fx_ = k.fx;
  }
  int AddPanel(const std::string& id, double cx, double cy, double z, double w, double h, bool target) {
    SceneObject o;
    o.id = id;
    o.label = target ? "stop" : "building";
    o.target = target;
    o.x0 = cx - 0.5 * w;
    o.x1 = cx + 0.5 * w;
    o.y0 = cy - 0.5 * h;
    o.y1 = cy + 0.5 * h;
    o.y0 += kEye;
    o.y1 += kEye;
    o.z_front = z;
    const int obj = scene_.AddObject(o);
    scene_.AddFacingQuad(obj, {cx, cy + kEye, z}, w, h, mat_, mat_);
    return obj;
  }
  TruthFrame Render() {
    StereoRenderer r(left_, right_, CameraEffects{}, CameraEffects{}, 3, 8);
    RenderedStereoFrame f;
    r.Render(scene_, 0, kRig, 1, &f);
    return f.truth;
  }
  // Panels are given in the rig frame; the rig stands kEye above the floor.
  static constexpr double kEye = 20.0;
  static constexpr Vec3 kRig{0, kEye, 0};
  Scene scene_;
  int mat_ = 0;
  SimCamera left_, right_;
  double fx_ = 0;
};

TEST_F(TruthRulesTest, UnoccludedPanelIsExact) {
  AddPanel("a", 0.3, 0.2, 10.0, 1.0, 0.8, true);
  const TruthFrame t = Render();
  ASSERT_EQ(t.objects.size(), 1u);
  EXPECT_NEAR(t.objects[0].size_m[0], 1.0, 1e-12);
  EXPECT_NEAR(t.objects[0].size_m[1], 0.8, 1e-12);
  EXPECT_NEAR(t.objects[0].position_m[0], 0.3, 1e-12);
  EXPECT_NEAR(t.objects[0].position_m[1], 0.2, 1e-12);
  EXPECT_NEAR(t.objects[0].position_m[2], 10.0, 1e-12);
  EXPECT_NEAR(t.objects[0].disparity_px, fx_ * 0.5 / 10.0, 1e-9);
  // The box is the pixels whose centres the panel covers (to a sample).
  const double u0 = 79.5 + fx_ * (0.3 - 0.5) / 10.0, u1 = 79.5 + fx_ * (0.3 + 0.5) / 10.0;
  EXPECT_NEAR(t.objects[0].bbox.x, std::round(u0), 1.0);
  EXPECT_NEAR(t.objects[0].bbox.x + t.objects[0].bbox.w - 1, std::round(u1), 1.0);
}

TEST_F(TruthRulesTest, OccludedSideClampsToTheVisiblePart) {
  // A panel 1 m wide at 10 m; an occluder at 5 m hides everything left of
  // x = 0 and runs off the left of the image.
  AddPanel("target", 0.0, 0.0, 10.0, 1.0, 0.6, true);
  AddPanel("occluder", -2.0, 0.0, 5.0, 4.0, 2.0, false);
  const TruthFrame t = Render();
  const TruthObject* target = FindTruth(t, "target");
  ASSERT_NE(target, nullptr);
  const double sample_m = 10.0 / (fx_ * 3);  // one sample's width at 10 m
  EXPECT_NEAR(target->size_m[0], 0.5, 1.5 * sample_m);
  EXPECT_NEAR(target->position_m[0], 0.25, sample_m);
  // Top and bottom are not occluded: exact.
  EXPECT_NEAR(target->size_m[1], 0.6, 1e-12);
  EXPECT_NEAR(target->position_m[2], 10.0, 1e-12);
  // The occluder itself is clipped by the image on the left.
  const TruthObject* occ = FindTruth(t, "occluder");
  ASSERT_NE(occ, nullptr);
  EXPECT_LT(occ->size_m[0], 4.0);
  EXPECT_NEAR(occ->size_m[1], 2.0, 1e-12);
  EXPECT_EQ(occ->bbox.x, 0);
}

TEST_F(TruthRulesTest, HiddenAndOutOfViewObjectsAreOmitted) {
  AddPanel("front", 0.0, 0.0, 5.0, 3.0, 3.0, false);
  AddPanel("hidden", 0.0, 0.0, 10.0, 0.5, 0.5, true);      // entirely behind "front"
  AddPanel("outside", 40.0, 0.0, 10.0, 1.0, 1.0, true);    // far right of the view
  AddPanel("behind", 0.0, 0.0, -3.0, 1.0, 1.0, true);      // behind the cameras
  const TruthFrame t = Render();
  EXPECT_NE(FindTruth(t, "front"), nullptr);
  EXPECT_EQ(FindTruth(t, "hidden"), nullptr);
  EXPECT_EQ(FindTruth(t, "outside"), nullptr);
  EXPECT_EQ(FindTruth(t, "behind"), nullptr);
}

TEST_F(TruthRulesTest, CullingDoesNotChangeThePicture) {
  // Tile size only changes which primitives a ray tests, never the result.
  for (int i = 0; i < 30; ++i) {
    std::string id = "p";
    id += std::to_string(i);
    AddPanel(id, -3.0 + 0.21 * i, -1.0 + 0.07 * i, 4.0 + 0.5 * i, 0.3, 0.4, i % 2);
  }
  RenderedStereoFrame a, b;
  StereoRenderer(left_, right_, CameraEffects{}, CameraEffects{}, 2, 4).Render(scene_, 0, kRig, 1, &a);
  StereoRenderer(left_, right_, CameraEffects{}, CameraEffects{}, 2, 64).Render(scene_, 0, kRig, 1, &b);
  EXPECT_TRUE(SameImage(a.left, b.left));
  EXPECT_TRUE(SameImage(a.right, b.right));
  EXPECT_EQ(ToJson(a.truth).dump(), ToJson(b.truth).dump());
  EXPECT_LT(a.stats.intersection_tests, b.stats.intersection_tests);
}

// The optimised path (per-tile cone culling) against the reference (every
// primitive for every ray), on the real drive with all effects on.
TEST(CullingTest, TiledRenderIsBitIdenticalToTheUnculledReference) {
  SimulationOptions o = ScenarioOptions("raven");
  o.aa = 1;  // the reference is slow: every ray tests every primitive
  SimulationOptions reference = o;
  reference.tile_px = 4096;  // >= the image: one tile, no culling
  Simulator culled(o), plain(reference);
  RenderedStereoFrame a, b;
  for (const int frame : {5, 50}) {
    culled.Render(frame, &a);
    plain.Render(frame, &b);
    EXPECT_TRUE(SameImage(a.left, b.left)) << frame;
    EXPECT_TRUE(SameImage(a.right, b.right)) << frame;
    EXPECT_TRUE(SameImage(a.right_ids, b.right_ids)) << frame;
    EXPECT_EQ(ToJson(a.truth).dump(), ToJson(b.truth).dump()) << frame;
    EXPECT_EQ(a.stats.samples, b.stats.samples);
    EXPECT_LT(a.stats.intersection_tests * 5, b.stats.intersection_tests) << "culling pays";
  }
}

TEST(CameraEffectsTest, GainNoiseAndBlurActOnTheRightCamera) {
  SimulationOptions o = ScenarioOptions("ideal");
  o.aa = 1;
  const RenderedStereoFrame clean = RenderStereoFrame(o, 30);
  SimulationOptions g = o;
  g.left_effects.gain_rgb = {1.2, 1.0, 1.0};  // red up on the left only
  const RenderedStereoFrame gained = RenderStereoFrame(g, 30);
  EXPECT_TRUE(SameImage(clean.right, gained.right));
  EXPECT_GT(cv::mean(gained.left)[2], cv::mean(clean.left)[2] * 1.1);
  EXPECT_NEAR(cv::mean(gained.left)[1], cv::mean(clean.left)[1], 1e-9);
  SimulationOptions n = o;
  n.right_effects.noise_sigma = 3.0;
  const RenderedStereoFrame noisy = RenderStereoFrame(n, 30);
  cv::Mat diff;
  cv::subtract(noisy.right, clean.right, diff, cv::noArray(), CV_32F);
  cv::Scalar mean, stddev;
  cv::meanStdDev(diff.reshape(1), mean, stddev);
  EXPECT_NEAR(stddev[0], 3.0, 0.3);
  EXPECT_NEAR(mean[0], 0.0, 0.2);
  EXPECT_EQ(ToJson(noisy.truth).dump(), ToJson(clean.truth).dump());  // truth ignores effects
}

TEST(SimulationOptionsTest, CheckNamesTheBadField) {
  SimulationOptions o;
  EXPECT_EQ(o.Check(), "");
  o.aa = 0;
  EXPECT_NE(o.Check().find("aa"), std::string::npos);
  o = SimulationOptions{};
  o.left_lens.k1 = -2.0;
  EXPECT_NE(o.Check().find("left_lens"), std::string::npos);
  o = SimulationOptions{};
  o.right_effects.gain_rgb = {1, -1, 1};
  EXPECT_NE(o.Check().find("right_effects.gain_rgb"), std::string::npos);
  o = SimulationOptions{};
  o.start_distance_m = 2.0;  // before the end
  EXPECT_NE(o.Check().find("start_distance_m"), std::string::npos);
  EXPECT_THROW(ScenarioOptions("nope"), std::invalid_argument);
  EXPECT_THROW(Simulator{o}, std::invalid_argument);
  for (const auto& name : ScenarioNames()) EXPECT_EQ(ScenarioOptions(name).Check(), "") << name;
}

TEST(ScenarioJsonTest, RecordsTheTrueParameters) {
  SimulationOptions o = ScenarioOptions("raven");
  o.frames = 5;
  Simulator sim(o);
  const auto j = nlohmann::json::parse(sim.ScenarioJson());
  EXPECT_EQ(j["scenario"], "raven");
  EXPECT_EQ(j["seed"], 1);
  EXPECT_DOUBLE_EQ(j["misalignment"]["shift_px"].get<double>(), 1.5);
  EXPECT_DOUBLE_EQ(j["cameras"]["left"]["k1"].get<double>(), -0.17);
  EXPECT_DOUBLE_EQ(j["cameras"]["right"]["fx"].get<double>(), sim.right_camera().intrinsics().fx);
  EXPECT_EQ(j["frame_rig"].size(), 5u);
  EXPECT_DOUBLE_EQ(j["frame_rig"][0]["distance_to_suv_m"].get<double>(), 60.0);
  EXPECT_DOUBLE_EQ(j["frame_rig"][4]["distance_to_suv_m"].get<double>(), 3.0);
  const Rig rig = sim.NominalRig();
  EXPECT_DOUBLE_EQ(rig.hfov_deg, 57.0);
  EXPECT_DOUBLE_EQ(rig.vfov_deg, 41.0);
  EXPECT_EQ(rig.Check(), "");
}

}  // namespace
}  // namespace raven::sim
