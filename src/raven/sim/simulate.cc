#include "raven/sim/simulate.h"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <stdexcept>
#include <system_error>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "raven/io/records.h"
#include "raven/io/rig_file.h"
#include "raven/sim/noise.h"

namespace raven::sim {
namespace fs = std::filesystem;
namespace {

using nlohmann::json;

SimCamera MakeCamera(const SimulationOptions& o, bool left) {
  const CameraIntrinsics k = IntrinsicsFromLens(o.width, o.height, left ? o.left_lens : o.right_lens);
  return SimCamera(k, left ? o.left_misalignment : Misalignment{},
                   cv::Point3d(left ? -o.baseline_m : 0.0, 0.0, 0.0));
}

json EffectsJson(const CameraEffects& e) {
  return {{"gain_rgb", e.gain_rgb},
          {"offset_rgb", e.offset_rgb},
          {"noise_sigma", e.noise_sigma},
          {"blur_sigma_px", e.blur_sigma_px}};
}

json CameraJson(const SimCamera& cam, const LensOptions& lens, const CameraEffects& effects) {
  const CameraIntrinsics& k = cam.intrinsics();
  const cv::Point3d c = cam.centre_in_rig_m();
  return {{"centre_in_rig_m", {c.x, c.y, c.z}},
          {"hfov_deg", lens.hfov_deg},
          {"vfov_deg", lens.vfov_deg},
          {"fx", k.fx},
          {"fy", k.fy},
          {"cx", k.cx},
          {"cy", k.cy},
          {"k1", k.k1},
          {"k2", k.k2},
          {"p1", k.p1},
          {"p2", k.p2},
          {"k3", k.k3},
          {"camera_matrix", {{k.fx, 0.0, k.cx}, {0.0, k.fy, k.cy}, {0.0, 0.0, 1.0}}},
          {"distortion", {k.k1, k.k2, k.p1, k.p2, k.k3}},
          {"effects", EffectsJson(effects)}};
}

// Removes a folder tree on scope exit unless released.
class TempDirGuard {
 public:
  explicit TempDirGuard(fs::path path) : path_(std::move(path)) {}
  TempDirGuard(const TempDirGuard&) = delete;
  TempDirGuard& operator=(const TempDirGuard&) = delete;
  ~TempDirGuard() {
    if (!path_.empty()) {
      std::error_code ignored;
      fs::remove_all(path_, ignored);
    }
  }
  void Release() { path_.clear(); }

 private:
  fs::path path_;
};

// The side-by-side preview video: left | right, upscaled with nearest
// neighbour so pixels stay honest, truth boxes on the right half.
class PreviewWriter {
 public:
  PreviewWriter(const std::string& requested, int width, int height, SimulationResult* result) {
    scale_ = std::max(1, static_cast<int>(std::ceil(1280.0 / (2.0 * width))));
    size_ = cv::Size(2 * width * scale_, height * scale_);
    fs::path target(requested);
    const fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
    if (!fs::is_directory(dir))
      throw std::runtime_error(requested + ": preview folder does not exist");
    if (Open(target, cv::VideoWriter::fourcc('m', 'p', '4', 'v'))) {
      result->preview_path = target.string();
      return;
    }
    fs::path avi = target;
    avi.replace_extension(".avi");
    if (Open(avi, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'))) {
      result->preview_path = avi.string();
      result->preview_note = "cannot open an mp4v writer for " + requested +
                             " (OpenCV built without a suitable backend?); wrote MJPG " +
                             avi.string() + " instead";
      return;
    }
    throw std::runtime_error(requested + ": cannot open a video writer (tried mp4v and MJPG .avi)");
  }
  PreviewWriter(const PreviewWriter&) = delete;
  PreviewWriter& operator=(const PreviewWriter&) = delete;
  ~PreviewWriter() {
    if (!committed_) {
      writer_.release();
      std::error_code ignored;
      fs::remove(temp_, ignored);
    }
  }

  void Add(const RenderedStereoFrame& f) {
    cv::Mat big_left, big_right;
    cv::resize(f.left, big_left, cv::Size(), scale_, scale_, cv::INTER_NEAREST);
    cv::resize(f.right, big_right, cv::Size(), scale_, scale_, cv::INTER_NEAREST);
    cv::hconcat(big_left, big_right, canvas_);
    const int ox = big_left.cols;
    for (const TruthObject& o : f.truth.objects) {
      const bool target = o.label != "tree" && o.label != "building" && o.label != "pole";
      const cv::Scalar colour = target ? cv::Scalar(0, 255, 255) : cv::Scalar(150, 150, 150);
      const cv::Rect r(ox + static_cast<int>(o.bbox.x) * scale_, static_cast<int>(o.bbox.y) * scale_,
                       static_cast<int>(o.bbox.w) * scale_, static_cast<int>(o.bbox.h) * scale_);
      cv::rectangle(canvas_, r, colour, target ? 2 : 1);
      if (target) {
        char text[96];
        std::snprintf(text, sizeof text, "%s %.1fm", o.label.c_str(), o.position_m[2]);
        cv::putText(canvas_, text, {r.x, std::max(12, r.y - 4)}, cv::FONT_HERSHEY_SIMPLEX, 0.45,
                    colour, 1, cv::LINE_AA);
      }
    }
    char caption[64];
    std::snprintf(caption, sizeof caption, "frame %lld   left | right (truth)",
                  static_cast<long long>(f.truth.frame));
    cv::putText(canvas_, caption, {8, size_.height - 8}, cv::FONT_HERSHEY_SIMPLEX, 0.5,
                cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
    writer_.write(canvas_);
  }

  void Commit() {
    writer_.release();
    std::error_code ec;
    fs::rename(temp_, final_, ec);
    committed_ = true;
    if (ec) {
      fs::remove(temp_, ec);
      throw std::runtime_error(final_.string() + ": cannot rename the preview into place");
    }
  }

 private:
  bool Open(const fs::path& target, int fourcc) {
    fs::path temp = target;
    std::string name = ".";
    name += target.stem().string();
    name += ".tmp";
    name += std::to_string(::getpid());
    name += target.extension().string();
    temp.replace_filename(name);
    try {
      if (!writer_.open(temp.string(), fourcc, 10.0, size_, true)) {
        std::error_code ignored;
        fs::remove(temp, ignored);
        return false;
      }
    } catch (const cv::Exception&) {
      return false;
    }
    temp_ = temp;
    final_ = target;
    return true;
  }

  int scale_ = 1;
  cv::Size size_;
  cv::VideoWriter writer_;
  cv::Mat canvas_;
  fs::path temp_, final_;
  bool committed_ = false;
};

std::string FrameName(int frame) {
  char name[32];
  std::snprintf(name, sizeof name, "%06d.png", frame);
  return name;
}

void WritePng(const fs::path& path, const cv::Mat& image) {
  bool ok = false;
  try {
    ok = cv::imwrite(path.string(), image);
  } catch (const cv::Exception& e) {
    throw std::runtime_error(path.string() + ": cannot write image: " + e.what());
  }
  if (!ok) throw std::runtime_error(path.string() + ": cannot write image");
}

}  // namespace

Simulator::Simulator(const SimulationOptions& options) : options_(options) {
  if (const std::string e = options.Check(); !e.empty()) throw std::invalid_argument(e);
  scene_ = BuildScene(options_);
  renderer_ = std::make_unique<StereoRenderer>(MakeCamera(options_, true), MakeCamera(options_, false),
                                               options_.left_effects, options_.right_effects,
                                               options_.aa, options_.tile_px);
}

void Simulator::Render(int frame, RenderedStereoFrame* out) {
  if (frame < 0 || frame >= options_.frames)
    throw std::invalid_argument("frame " + std::to_string(frame) + " out of range [0, " +
                                std::to_string(options_.frames) + ")");
  renderer_->Render(scene_, frame, RigPosition(frame),
                    DeriveSeed(options_.seed, 3, static_cast<uint64_t>(frame)), out);
}

Rig Simulator::NominalRig() const {
  Rig rig;
  rig.image_width = options_.width;
  rig.image_height = options_.height;
  rig.baseline_m = options_.baseline_m;
  rig.hfov_deg = options_.nominal_hfov_deg;
  rig.vfov_deg = options_.nominal_vfov_deg;
  rig.camera_height_m = options_.camera_height_m;
  return rig;
}

std::string Simulator::ScenarioJson() const {
  const SimulationOptions& o = options_;
  const double roll = o.left_misalignment.roll_deg * M_PI / 180.0;
  const double cxc = 0.5 * (o.width - 1), cyc = 0.5 * (o.height - 1);
  const double c = std::cos(roll), s = std::sin(roll);
  json j;
  j["format"] = "raven-sim-scenario/1";
  j["scenario"] = o.scenario;
  j["scene"] = o.scene == SceneKind::kCrosshair ? "crosshair" : "drive";
  j["seed"] = o.seed;
  j["frames"] = o.frames;
  j["aa"] = o.aa;
  j["image_width"] = o.width;
  j["image_height"] = o.height;
  j["baseline_m"] = o.baseline_m;
  j["camera_height_m"] = o.camera_height_m;
  j["nominal"] = {{"hfov_deg", o.nominal_hfov_deg}, {"vfov_deg", o.nominal_vfov_deg}};
  j["frames_of_reference"] =
      "rig: CONTRACT (origin at the right camera's optical centre, x right, y up, z forward, "
      "metres); world: ground at y = 0, road along +z, axes parallel to the rig's; rig = world - "
      "rig_position_world_m. Camera models: OpenCV pinhole + (k1, k2, p1, p2, k3) on "
      "normalised coordinates (x right, y down), pixel centres at integers.";
  j["cameras"] = {{"left", CameraJson(left_camera(), o.left_lens, o.left_effects)},
                  {"right", CameraJson(right_camera(), o.right_lens, o.right_effects)}};
  j["misalignment"] = {
      {"camera", "left"},
      {"shift_px", o.left_misalignment.shift_px},
      {"roll_deg", o.left_misalignment.roll_deg},
      {"yaw_deg", o.left_misalignment.yaw_deg},
      {"yaw_convention",
       "the whole left camera turned about the rig's vertical axis, + towards +x: disparities "
       "shrink by about f tan(yaw_deg)"},
      {"convention",
       "the left-image row that matches right-image row r at column c is r + shift_px + "
       "tan(roll_deg) * (c - (W-1)/2) to first order (CONTRACT raven register); rendered as "
       "sensor = ideal_to_sensor * [u v 1]^T applied after the lens model"},
      {"ideal_to_sensor",
       {{c, -s, cxc - c * cxc + s * cyc}, {s, c, cyc - s * cxc - c * cyc + o.left_misalignment.shift_px}}}};
  if (o.scene == SceneKind::kDrive)
    j["drive"] = {{"start_distance_m", o.start_distance_m},
                  {"end_distance_m", o.end_distance_m},
                  {"suv_rear_z_world_m", kDriveSuvRearZ},
                  {"lane_centre_x_world_m", kDriveLaneCentreX}};
  json frames = json::array();
  for (int f = 0; f < o.frames; ++f) {
    const Vec3 p = RigPosition(f);
    json jf = {{"frame", f}, {"rig_position_world_m", {p.x, p.y, p.z}}};
    if (o.scene == SceneKind::kDrive) {
      jf["distance_to_suv_m"] = kDriveSuvRearZ - p.z;
    } else {
      const CrosshairTarget t = CrosshairTargetForFrame(o, f);
      jf["target_in_rig_m"] = {t.centre_in_rig_m.x, t.centre_in_rig_m.y, t.centre_in_rig_m.z};
      jf["grid"] = {{"horizontal", t.horizontal}, {"depth", t.depth}, {"height", t.height}};
    }
    frames.push_back(jf);
  }
  j["frame_rig"] = frames;
  return j.dump(2) + "\n";
}

RenderedStereoFrame RenderStereoFrame(const SimulationOptions& options, int frame) {
  Simulator sim(options);
  RenderedStereoFrame out;
  sim.Render(frame, &out);
  return out;
}

SimulationResult Simulate(const SimulationOptions& options, const std::string& out_dir,
                          const SimulateOutputOptions& output, const ProgressCallback& progress) {
  using Clock = std::chrono::steady_clock;
  const auto t_start = Clock::now();
  if (const std::string e = options.Check(); !e.empty()) throw std::invalid_argument(e);
  if (out_dir.empty()) throw std::invalid_argument("out_dir is empty");
  fs::path out = fs::path(out_dir).lexically_normal();
  if (out.filename().empty()) out = out.parent_path();
  if (out.empty() || out == "." || out == "..")
    throw std::invalid_argument(out_dir + ": not a usable output folder name");

  std::error_code ec;
  const bool existed = fs::exists(out, ec);
  if (existed) {
    if (!fs::is_directory(out, ec))
      throw std::runtime_error(out.string() + ": exists and is not a folder");
    if (!fs::is_empty(out, ec) && !output.force)
      throw std::runtime_error(out.string() + ": exists and is not empty (use --force to replace it)");
  }
  const fs::path parent = out.has_parent_path() ? out.parent_path() : fs::path(".");
  fs::create_directories(parent, ec);
  if (!fs::is_directory(parent)) throw std::runtime_error(parent.string() + ": cannot create folder");
  const std::string name = out.filename().string();
  const std::string pid = std::to_string(::getpid());
  const fs::path temp = parent / ("." + name + ".tmp" + pid);
  fs::remove_all(temp, ec);
  if (!fs::create_directories(temp / "left", ec) || !fs::create_directories(temp / "right", ec))
    throw std::runtime_error(temp.string() + ": cannot create temporary folder: " + ec.message());
  TempDirGuard guard(temp);

  SimulationResult result;
  Simulator sim(options);
  WriteRigFile((temp / "rig.yml").string(), sim.NominalRig());
  std::ofstream truth(temp / "truth.jsonl", std::ios::binary);
  if (!truth) throw std::runtime_error((temp / "truth.jsonl").string() + ": cannot create file");
  std::unique_ptr<PreviewWriter> preview;
  if (!output.preview_path.empty())
    preview = std::make_unique<PreviewWriter>(output.preview_path, options.width, options.height,
                                              &result);

  RenderedStereoFrame frame;
  std::set<std::string> seen, target_ids;
  for (const SceneObject& s : sim.scene().objects)
    if (s.target) target_ids.insert(s.id);
  double render_seconds = 0;
  for (int f = 0; f < options.frames; ++f) {
    const auto t0 = Clock::now();
    sim.Render(f, &frame);
    render_seconds += std::chrono::duration<double>(Clock::now() - t0).count();
    WritePng(temp / "left" / FrameName(f), frame.left);
    WritePng(temp / "right" / FrameName(f), frame.right);
    WriteJsonLine(truth, ToJson(frame.truth));
    if (!truth) throw std::runtime_error((out / "truth.jsonl").string() + ": write failed");
    for (const TruthObject& o : frame.truth.objects) {
      ++result.object_boxes;
      if (target_ids.count(o.id)) ++result.target_boxes;
      seen.insert(o.id);
    }
    if (preview) preview->Add(frame);
    ++result.frames;
    if (progress) progress(f + 1, options.frames);
  }
  truth.close();
  if (truth.fail()) throw std::runtime_error((out / "truth.jsonl").string() + ": write failed");
  {
    std::ofstream scenario(temp / "scenario.json", std::ios::binary);
    scenario << sim.ScenarioJson();
    scenario.close();
    if (scenario.fail()) throw std::runtime_error((out / "scenario.json").string() + ": write failed");
  }

  // Commit: swap the finished folder into place.
  if (existed) {
    const fs::path old = parent / ("." + name + ".old" + pid);
    fs::remove_all(old, ec);
    fs::rename(out, old, ec);
    if (ec) throw std::runtime_error(out.string() + ": cannot move the old folder aside: " + ec.message());
    fs::rename(temp, out, ec);
    if (ec) {
      std::error_code ignored;
      fs::rename(old, out, ignored);
      throw std::runtime_error(out.string() + ": cannot rename the new folder into place: " +
                               ec.message());
    }
    fs::remove_all(old, ec);
  } else {
    fs::rename(temp, out, ec);
    if (ec)
      throw std::runtime_error(out.string() + ": cannot rename the new folder into place: " +
                               ec.message());
  }
  guard.Release();
  if (preview) preview->Commit();

  result.distinct_objects = static_cast<int>(seen.size());
  result.render_seconds = render_seconds;
  result.out_dir = out.string();
  result.total_seconds = std::chrono::duration<double>(Clock::now() - t_start).count();
  return result;
}

}  // namespace raven::sim
