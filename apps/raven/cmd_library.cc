// raven library build|views|eval: the object library of multiscale
// nominal-frequency recognition (thesis 3.8, 4.6; CONTRACT "Object library
// and recognition").
//   build --images DIR --out LIB   DIR/<label>/*.png, one folder per label
//   views --out DIR                the simulator's five signs as the raven
//                                  camera sees them, as DIR/<label>/*.png
//   eval --out REPORT_DIR          the thesis 4.6 evaluation with the NCC
//                                  baseline, threshold curves as PNG
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "commands.h"
#include "raven/io/atomic_file.h"
#include "raven/recognition/library_file.h"
#include "raven/recognition/object_library.h"
#include "raven/recognition/recognition_eval.h"
#include "raven/recognition/sign_views.h"

namespace raven::cli {
namespace {

namespace fs = std::filesystem;
namespace rec = raven::recognition;

struct LibraryFlags {
  // build
  std::string images, out, planes = "bgr", mode = "per-scale";
  double margin = 0.5, chromaticity_weight = 1.0;
  bool no_chromaticity = false, ignore_alpha = false;
  // views
  std::string views_out;
  int views_per_label = rec::SignViewSetOptions{}.views_per_label;
  uint64_t views_seed = rec::SignViewSetOptions{}.seed;
  double jitter = 0.0;
  std::string camera = "raven";  // views, eval: SignCameraByName
  // eval
  std::string eval_out, library;
  int images_per_sign = rec::RecognitionEvalOptions{}.images_per_sign;
  uint64_t eval_seed = rec::RecognitionEvalOptions{}.seed;
  double eval_jitter = 0.0;
  bool no_baseline = false, no_plots = false, save_images = false, quiet = false;
};

void PrintTraining(const rec::ObjectLibrary& lib) {
  for (size_t i = 0; i < lib.labels.size(); ++i) {
    const rec::LabelTraining& t = lib.training[i];
    std::cout << "  " << lib.labels[i] << ": " << t.views << " views; leave-one-out mistakes: single "
              << t.single_misses << " misses + " << t.single_false_alarms << " false alarms, per-scale "
              << t.per_scale_misses << " + " << t.per_scale_false_alarms << "\n";
  }
}

int RunBuild(const LibraryFlags& f) {
  rec::LibraryBuildOptions options;
  options.signature.planes = *rec::ParseSignaturePlanes(f.planes);
  options.default_mode = *rec::ParseThresholdMode(f.mode);
  options.margin_position = f.margin;
  options.signature.chromaticity = !f.no_chromaticity;
  options.chromaticity_weight = f.chromaticity_weight;
  options.use_alpha = !f.ignore_alpha;
  const std::vector<rec::LabelledImage> images = rec::ReadLabelledImages(f.images);
  rec::ObjectLibrary lib;
  try {
    lib = rec::BuildLibrary(images, options);
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(f.images + ": " + e.what());
  }
  rec::WriteLibraryFile(f.out, lib);
  if (!f.quiet) {
    std::cout << "wrote " << f.out << ": " << lib.labels.size() << " labels, " << lib.views.size()
              << " views, " << rec::SignaturePlanesName(lib.signature.planes) << " signatures, default "
              << rec::ThresholdModeName(lib.default_mode) << " thresholds\n";
    PrintTraining(lib);
  }
  return 0;
}

int RunViews(const LibraryFlags& f) {
  rec::SignViewSetOptions options;
  options.views_per_label = f.views_per_label;
  options.seed = f.views_seed;
  options.box_jitter_px = f.jitter;
  const std::vector<rec::LabelledImage> images =
      rec::AsLabelledImages(rec::RenderSignViewSet(options, *rec::SignCameraByName(f.camera)));
  for (const rec::LabelledImage& im : images) {
    const fs::path path = fs::path(f.views_out) / im.source;
    std::error_code ec;
    fs::create_directories(path.parent_path(), ec);
    if (ec) throw std::runtime_error(path.parent_path().string() + ": cannot create folder: " + ec.message());
    WriteImageAtomically(path, im.image);
  }
  if (!f.quiet)
    std::cout << "wrote " << images.size() << " views (BGRA PNG, alpha = the sign's coverage) to " << f.views_out
              << "/<label>/\n";
  return 0;
}

int RunEval(const LibraryFlags& f) {
  rec::RecognitionEvalOptions options;
  options.images_per_sign = f.images_per_sign;
  options.seed = f.eval_seed;
  options.box_jitter_px = f.eval_jitter;
  options.baseline = !f.no_baseline;
  options.camera = *rec::SignCameraByName(f.camera);
  options.views.views_per_label = f.views_per_label;
  options.build.signature.planes = *rec::ParseSignaturePlanes(f.planes);
  options.build.signature.chromaticity = !f.no_chromaticity;
  options.build.chromaticity_weight = f.chromaticity_weight;
  options.build.margin_position = f.margin;
  options.build.use_alpha = !f.ignore_alpha;
  if (options.seed == options.views.seed)
    throw CLI::ValidationError("--seed", "must differ from the library views' seed " +
                                             std::to_string(options.views.seed));
  rec::ObjectLibrary given;
  if (!f.library.empty()) given = rec::ReadLibraryFile(f.library);
  const rec::RecognitionEvalReport report =
      rec::EvaluateSignRecognition(options, f.library.empty() ? nullptr : &given);
  rec::RecognitionPlotOptions plots;
  if (f.no_plots) plots.gnuplot = "/nonexistent/gnuplot-disabled";
  const std::vector<std::string> pngs = rec::WriteRecognitionReport(report, f.eval_out, plots);
  if (f.save_images) {
    const std::vector<rec::SignView> tests = rec::RenderTestSet(options);
    int i = 0;
    for (const rec::SignView& t : tests) {
      char name[64];
      std::snprintf(name, sizeof name, "%03.0fm", t.params.distance_m);
      const fs::path dir = fs::path(f.eval_out) / "images" / name / t.params.label;
      std::error_code ec;
      fs::create_directories(dir, ec);
      char file[32];
      std::snprintf(file, sizeof file, "%04d.png", i++);
      WriteImageAtomically(dir / file, t.image(t.box));
    }
  }
  if (!f.quiet) {
    std::cout << rec::MarkdownTable(report);
    std::cout << "wrote " << f.eval_out << "/metrics.json, table.md";
    for (const std::string& p : pngs) std::cout << ", " << p;
    if (pngs.empty() && !f.no_plots) std::cout << " (gnuplot not found: no plots)";
    if (f.save_images) std::cout << ", images/<distance>/<sign>/*.png";
    std::cout << "\n";
  }
  return 0;
}

}  // namespace

Command AddLibraryCommand(CLI::App& root) {
  auto f = std::make_shared<LibraryFlags>();
  Command c;
  CLI::App* app = root.add_subcommand(
      "library",
      "Object libraries for multiscale nominal-frequency recognition (thesis 3.8): build one\n"
      "from labelled images, render the simulator's signs as views, or evaluate recognition\n"
      "like thesis 4.6. The default library of the five thesis signs is generated at build\n"
      "time as build/signs.ravenlib.");
  app->require_subcommand(1);
  c.app = app;

  CLI::App* build = app->add_subcommand(
      "build",
      "Build a library from DIR/<label>/*.png (one folder per label, at least 2 images each; the\n"
      "whole image is the object). A PNG's alpha, when present, marks the object's pixels: it\n"
      "weights the sub-images, and the colour is used as stored. Thresholds are chosen per label\n"
      "by leave-one-out on the images themselves, to minimise mistakes (thesis 4.6).");
  build->add_option("--images", f->images, "Folder DIR with one sub-folder of PNGs per label")
      ->required()
      ->check(CLI::ExistingDirectory);
  build->add_option("--out", f->out, "Library file LIB to write (JSON, written atomically)")->required();
  build->add_option("--planes", f->planes,
                    "Image planes with a nominal frequency per sub-image: bgr (3, colour) or gray "
                    "(1, (B+G+R)/3 as thesis 3.3); default bgr")
      ->check(CLI::IsMember({"bgr", "gray"}));
  build->add_option("--mode", f->mode,
                    "Thresholds recognizers use by default: per-scale (one per sign and sub-image "
                    "size, thesis 5.2) or single (one per sign, 4.6); both are stored; default per-scale")
      ->check(CLI::IsMember({"per-scale", "single"}));
  build->add_option("--margin", f->margin,
                    "Where each threshold sits in its interval of fewest leave-one-out mistakes: 0 = "
                    "tightest, 1 = loosest; default 0.5")
      ->check(CLI::Range(0.0, 1.0));
  build->add_flag("--no-chromaticity", f->no_chromaticity,
                  "Signatures without the per-sub-image chromaticity (F alone, as the thesis)");
  build->add_option("--chromaticity-weight", f->chromaticity_weight,
                    "Weight of the mean chromaticity difference against the mean F difference in the "
                    "level distance (default 1)")
      ->check(CLI::Range(0.0, 100.0));
  build->add_flag("--ignore-alpha", f->ignore_alpha,
                  "Do not weight sub-images by the PNGs' alpha: background sub-images count too");
  build->add_flag("--quiet", f->quiet, "Print nothing on success");

  CLI::App* views = app->add_subcommand(
      "views",
      "Write the simulator's five library signs as the raven camera (160x120, 55x40 deg) sees them\n"
      "at 8-60 m, with +-10 deg rotation, +-30 % illumination, blur 0.3-0.7 px and noise 3 levels,\n"
      "as DIR/<label>/*.png (BGRA: the box crop, alpha = the sign's coverage): the input of\n"
      "'raven library build' that gives the default library.");
  views->add_option("--out", f->views_out, "Output folder DIR")->required();
  views->add_option("--views-per-label", f->views_per_label,
                    "Views per sign (default " + std::to_string(f->views_per_label) + ")")
      ->check(CLI::Range(2, 100000));
  views->add_option("--seed", f->views_seed, "Random seed (default " + std::to_string(f->views_seed) + ")");
  views->add_option("--box-jitter-px", f->jitter, "Random error of each box edge, whole pixels (default 0)")
      ->check(CLI::Range(0.0, 8.0));
  views->add_option("--camera", f->camera,
                    "Camera the signs are seen through: raven (160x120, 55x40 deg, default: the "
                    "default library) | hd (1280x720, 60x36 deg, the simulator's hd scenario)")
      ->check(CLI::IsMember({"raven", "hd"}));
  views->add_flag("--quiet", f->quiet, "Print nothing on success");

  CLI::App* eval = app->add_subcommand(
      "eval",
      "The evaluation of thesis 4.6 on the simulator's signs: the five library signs and four signs\n"
      "not in the library (speed-limit, one-way, no-parking, school) at the sizes they have at 10,\n"
      "25 and 50 m through the raven optics, with +-10 deg rotation, +-30 % illumination, blur and\n"
      "noise; nominal-frequency recognition with single and per-scale thresholds, the thesis's own\n"
      "signature (grayscale F alone) and NCC template matching (cv::matchTemplate) on the same\n"
      "images. Writes\n"
      "REPORT_DIR/metrics.json, table.md and thresholds_<sign>.png (false alarms and missed\n"
      "detections against threshold, Figures 4.32-4.36; needs gnuplot).");
  eval->add_option("--out", f->eval_out, "Report folder REPORT_DIR")->required();
  eval->add_option("--library", f->library,
                   "Evaluate this library (must hold the five sign labels) instead of building one from "
                   "the default views")
      ->check(CLI::ExistingFile);
  eval->add_option("--images-per-sign", f->images_per_sign,
                   "Test images per sign and distance (default " + std::to_string(f->images_per_sign) + ")")
      ->check(CLI::Range(1, 10000));
  eval->add_option("--seed", f->eval_seed,
                   "Seed of the test images (default " + std::to_string(f->eval_seed) +
                       "; never the views' seed)");
  eval->add_option("--box-jitter-px", f->eval_jitter,
                   "Random error of each test box edge, whole pixels (default 0: the true box)")
      ->check(CLI::Range(0.0, 8.0));
  eval->add_option("--views-per-label", f->views_per_label,
                   "Library views per sign when the library is built here (default " +
                       std::to_string(f->views_per_label) + ", as the default library)")
      ->check(CLI::Range(2, 100000));
  eval->add_option("--planes", f->planes, "Signature planes when the library is built here: bgr or gray (default bgr)")
      ->check(CLI::IsMember({"bgr", "gray"}));
  eval->add_flag("--no-chromaticity", f->no_chromaticity,
                 "Library built here without the per-sub-image chromaticity (F alone, as the thesis)");
  eval->add_option("--chromaticity-weight", f->chromaticity_weight,
                   "Weight of chromaticity against F in the level distance (default 1)")
      ->check(CLI::Range(0.0, 100.0));
  eval->add_option("--margin", f->margin, "Threshold position in the leave-one-out interval (default 0.5)")
      ->check(CLI::Range(0.0, 1.0));
  eval->add_flag("--ignore-alpha", f->ignore_alpha,
                 "Library built here without coverage weights (background sub-images count too)");
  eval->add_option("--camera", f->camera,
                   "Camera of the test images and of the library built here: raven (160x120, 55x40 "
                   "deg: a sign is 12, 5 and 2.3 px across at 10, 25, 50 m; default) | hd (1280x720, "
                   "60x36 deg: 83, 33, 17 px). A --library must have been built for the same camera")
      ->check(CLI::IsMember({"raven", "hd"}));
  eval->add_flag("--no-baseline", f->no_baseline, "Skip the NCC baseline");
  eval->add_flag("--no-plots", f->no_plots, "Do not run gnuplot");
  eval->add_flag("--save-images", f->save_images,
                 "Also write the test crops as REPORT_DIR/images/<distance>/<sign>/*.png (input for "
                 "'raven recognize')");
  eval->add_flag("--quiet", f->quiet, "Print nothing on success");

  c.run = [f, build, views, eval]() -> int {
    if (build->parsed()) return RunBuild(*f);
    if (views->parsed()) return RunViews(*f);
    if (eval->parsed()) return RunEval(*f);
    return 2;
  };
  return c;
}

}  // namespace raven::cli
