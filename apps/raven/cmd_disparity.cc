// raven disparity --left L --right R --max-disparity N --out D.pfm [...]:
// a dense left-reference disparity map (CONTRACT: little-endian PFM, +inf
// where unknown) from a rectified pair by census + semi-global matching
// (raven/dense), and what a user wants from it: a colour-mapped PNG, depth
// in metres and a coloured point cloud with a rig file, and the Middlebury /
// KITTI error against a ground-truth disparity map. A thin layer over
// raven::dense::DenseMatcher.
#include <cmath>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>

#include <opencv2/imgcodecs.hpp>

#include "commands.h"
#include "size_text.h"
#include "raven/dense/dense_matcher.h"
#include "raven/dense/dense_metrics.h"
#include "raven/dense/dense_outputs.h"
#include "raven/dense/pfm.h"
#include "raven/io/atomic_file.h"
#include "raven/io/rig_file.h"
#include "raven/source/image_file.h"

namespace raven::cli {
namespace {

struct DisparityFlags {
  std::string left, right, out, png, rig, depth, ply, truth;
  int min_disparity = 0;
  int max_disparity = -1;
  std::string census = "7x7";
  int p1 = -1, p2 = -1, p2_gradient_scale = -1;  // -1: the library default
  int paths = 0, band_paths = 0;                 // 0: the library default
  std::string subpixel, hole_fill;
  int uniqueness = -1, lr_tolerance = -2, speckle_size = -1;
  double speckle_range = -1;
  int levels = -2, band = 0;
  int threads = 0;
  double truth_scale = 1.0, bad_threshold = 2.0, max_depth_m = 0;
  bool quiet = false;
};

// "WxH" with odd sides; the validator already checked the form.
std::pair<int, int> ParseWindow(const std::string& s) { return *ParseWxH(s); }

CLI::Validator WindowValidator() {
  return CLI::Validator(
      [](std::string& s) -> std::string {
        const std::optional<std::pair<int, int>> wh = ParseWxH(s);
        if (!wh) return "census window must look like 9x7, got '" + s + "'";
        const auto [w, h] = *wh;
        if (w < 1 || h < 1 || w % 2 == 0 || h % 2 == 0 || w * h < 2 || w * h > 65)
          return "census window must be WxH with odd sides and 2..65 pixels (64-bit codes), got " + s;
        return {};
      },
      "WxH");
}

cv::Mat ReadImage(const std::string& path) {
  // The declared size is checked before decoding (image_file.h).
  return ReadImageFileChecked(path);
}

int RunDisparity(const DisparityFlags& f) {
  dense::DenseOptions options;
  options.min_disparity = f.min_disparity;
  options.max_disparity = f.max_disparity;
  std::tie(options.census_width, options.census_height) = ParseWindow(f.census);
  if (f.p1 >= 0) options.p1 = f.p1;
  if (f.p2 >= 0) options.p2 = f.p2;
  if (f.p2_gradient_scale >= 0) options.p2_gradient_scale = f.p2_gradient_scale;
  if (f.paths) options.paths = f.paths;
  if (f.band_paths) options.band_paths = f.band_paths;
  if (!f.subpixel.empty()) options.subpixel = dense::ParseSubpixel(f.subpixel);
  if (!f.hole_fill.empty()) options.hole_fill = dense::ParseHoleFill(f.hole_fill);
  if (f.uniqueness >= 0) options.uniqueness_percent = f.uniqueness;
  if (f.lr_tolerance >= -1) options.lr_tolerance_px = f.lr_tolerance;
  if (f.speckle_size >= 0) options.speckle_size_px = f.speckle_size;
  if (f.speckle_range >= 0) options.speckle_range_px = f.speckle_range;
  if (f.levels >= -1) options.pyramid_levels = f.levels;
  if (f.band) options.band_px = f.band;
  options.threads = f.threads > 0 ? f.threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  // Flag combinations the validators cannot see (p2 < p1, ...) are usage errors.
  if (const std::string e = options.Check(); !e.empty()) throw CLI::ValidationError("options", e);

  const cv::Mat left = ReadImage(f.left), right = ReadImage(f.right);
  if (left.size() != right.size())
    throw std::runtime_error(f.right + ": " + std::to_string(right.cols) + "x" + std::to_string(right.rows) +
                             ", but " + f.left + " is " + std::to_string(left.cols) + "x" +
                             std::to_string(left.rows) + "; a rectified pair has one size");
  std::optional<Rig> rig;
  if (!f.rig.empty()) rig = ReadRigFile(f.rig);
  cv::Mat truth;
  if (!f.truth.empty()) {
    truth = dense::ReadDisparityTruth(f.truth, f.truth_scale);
    if (truth.size() != left.size())
      throw std::runtime_error(f.truth + ": truth is " + std::to_string(truth.cols) + "x" +
                               std::to_string(truth.rows) + ", the images " + std::to_string(left.cols) + "x" +
                               std::to_string(left.rows));
  }

  dense::DenseMatcher matcher(options);
  const dense::DenseResult result = matcher.Compute(left, right);
  const dense::DenseStats& s = result.stats;

  dense::WritePfm(f.out, result.disparity_px);
  if (!f.png.empty()) {
    dense::ColouriseOptions colour;
    colour.min_disparity_px = options.min_disparity;
    colour.max_disparity_px = options.max_disparity;
    cv::Mat png;
    dense::ColouriseDisparity(result.disparity_px, colour, png);
    WriteImageAtomically(f.png, png);
  }
  double focal_px = 0;
  int points = -1;
  if (rig) {
    focal_px = dense::DenseFocalLengthPx(*rig, left.cols);
    if (!f.depth.empty()) {
      cv::Mat depth;
      dense::DisparityToDepth(result.disparity_px, focal_px, rig->baseline_m, depth);
      dense::WritePfm(f.depth, depth);
    }
    if (!f.ply.empty())
      points = dense::WritePointCloudPly(f.ply, result.disparity_px, left, focal_px, rig->baseline_m, -1, -1,
                                         f.max_depth_m)
                   .points;
  }

  const double pixels = static_cast<double>(left.total());
  const double coverage = s.valid / pixels;
  std::ostringstream json;
  json << std::setprecision(6) << "{\"width\": " << left.cols << ", \"height\": " << left.rows
       << ", \"levels\": " << s.levels << ", \"valid\": " << coverage << ", \"filled\": " << s.filled / pixels
       << ", \"ms\": " << s.total_ms;
  if (points >= 0) json << ", \"points\": " << points;
  if (focal_px > 0) json << ", \"focal_px\": " << focal_px;
  if (!truth.empty()) {
    const dense::DisparityErrorStats e = dense::EvaluateDisparity(result.disparity_px, truth, f.bad_threshold);
    json << ", \"truth\": {\"known\": " << e.known << ", \"bad\": " << e.bad_rate() << ", \"bad_threshold_px\": "
         << f.bad_threshold << ", \"d1\": " << e.d1_rate() << ", \"coverage\": " << e.coverage()
         << ", \"mae_px\": " << e.mean_abs_error_px() << "}";
  }
  json << "}";
  if (!f.quiet) {
    std::cout << "raven disparity: " << left.cols << "x" << left.rows << ", disparities " << options.min_disparity
              << ".." << options.max_disparity << ", " << s.levels << " level(s), " << options.threads
              << " thread(s), " << std::fixed << std::setprecision(1) << s.total_ms << " ms; " << 100 * coverage
              << " % passed the checks, " << 100 * s.filled / pixels << " % filled\n"
              << std::defaultfloat;
    std::cout << "wrote " << f.out;
    for (const std::string* p : {&f.png, &f.depth, &f.ply})
      if (!p->empty()) std::cout << ", " << *p;
    std::cout << "\n";
  }
  std::cout << json.str() << "\n";
  return 0;
}

}  // namespace

Command AddDisparityCommand(CLI::App& root) {
  auto f = std::make_shared<DisparityFlags>();
  Command c;
  CLI::App* app = root.add_subcommand(
      "disparity",
      "Dense disparity of a rectified stereo pair by census + semi-global matching (issue 9).\n"
      "Writes the LEFT-reference disparity map as little-endian PFM (the Middlebury format, rows\n"
      "bottom to top, +inf where unknown): left pixel (x, y) with disparity d > 0 shows what right\n"
      "pixel (x - d, y) shows (CONTRACT). How: census transform (--census), SGM aggregation over 4 or\n"
      "8 paths with penalties P1, P2 (P2 lowered at intensity edges), coarse to fine (a half-size\n"
      "pyramid; finer levels search --band disparities around the coarser answer), winner-takes-all\n"
      "with subpixel refinement, uniqueness and left-right checks, speckle removal, and hole filling\n"
      "(occlusions and borders get the farther of their row neighbours). Optionally: a colour-mapped\n"
      "PNG, and with --rig depth in metres (PFM, z = f * baseline / d) and a coloured point cloud (PLY)\n"
      "in the CONTRACT frame (origin at the right camera, x right, y up, z forward, metres). The last\n"
      "line on stdout is a JSON summary: width, height, levels, valid (share of pixels that passed every\n"
      "check), filled (share given a value by hole filling), ms; with --rig focal_px (and points with\n"
      "--ply); with --truth a 'truth' object: known pixels, bad (share off by more than --bad-threshold\n"
      "or missing, the Middlebury bad-N), d1 (KITTI: > 3 px and > 5 %, or missing), coverage, mae_px.");
  c.app = app;
  app->add_option("--left", f->left, "Left image (reference), rectified; any format OpenCV reads")
      ->required()
      ->check(CLI::ExistingFile);
  app->add_option("--right", f->right, "Right image, rectified, the left image's size")
      ->required()
      ->check(CLI::ExistingFile);
  app->add_option("--max-disparity", f->max_disparity,
                  "Largest disparity searched, pixels, inclusive (OpenCV's numDisparities = N + 1); time\n"
                  "grows with it")
      ->required()
      ->check(CLI::Range(0, 2000));
  app->add_option("--min-disparity", f->min_disparity,
                  "Smallest disparity searched, pixels (negative for converging cameras; default 0)")
      ->check(CLI::Range(-2000, 2000))
      ->capture_default_str();
  app->add_option("--out", f->out, "Disparity map to write, PFM (written atomically)")->required();
  app->add_option("--png", f->png,
                  "Also write a colour-mapped disparity PNG (turbo: near red, far blue, unknown black;\n"
                  "scaled from --min-disparity to --max-disparity)");
  app->add_option("--rig", f->rig,
                  "Rig file (CONTRACT rig.yml) for depth and the point cloud: baseline_m, and the focal length\n"
                  "from M2 when calibrated, else (image_width / 2) / tan(hfov_deg / 2), scaled to these images'\n"
                  "width")
      ->check(CLI::ExistingFile);
  CLI::Option* depth = app->add_option("--depth", f->depth,
                                       "Also write depth z in metres per left pixel, PFM (+inf where unknown); needs --rig");
  CLI::Option* ply = app->add_option("--ply", f->ply,
                                     "Also write a coloured point cloud, binary PLY, one vertex per known pixel, in the\n"
                                     "CONTRACT frame (origin at the RIGHT camera); needs --rig");
  app->add_option("--max-depth-m", f->max_depth_m, "Leave points farther than this out of the PLY, metres (0: keep all)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app->add_option("--census", f->census, "Census window WxH, odd sides, at most 64 bits (default 7x7)")
      ->check(WindowValidator())
      ->capture_default_str();
  app->add_option("--p1", f->p1, "SGM penalty of a 1 px disparity step, Hamming units (default 10)")
      ->check(CLI::Range(0, dense::kMaxP2));
  app->add_option("--p2", f->p2, "SGM penalty of a larger jump, Hamming units, >= P1 and <= 190 (default 96)")
      ->check(CLI::Range(0, dense::kMaxP2));
  app->add_option("--p2-gradient-scale", f->p2_gradient_scale,
                  "P2 adaptation: P2 * s / (s + |intensity step|), at least P1; 0 keeps P2 constant (default 16)")
      ->check(CLI::Range(0, 255));
  app->add_option("--paths", f->paths, "Aggregation paths on the coarsest level: 4 or 8 (default 4)")
      ->check(CLI::IsMember({4, 8}));
  app->add_option("--band-paths", f->band_paths,
                  "Paths on the finer, banded levels: 2 (left-right only), 4 or 8 (default 2)")
      ->check(CLI::IsMember({2, 4, 8}));
  app->add_option("--subpixel", f->subpixel, "Subpixel refinement: none, parabola or equiangular (default equiangular)")
      ->check(CLI::IsMember({"none", "parabola", "equiangular"}));
  app->add_option("--uniqueness", f->uniqueness,
                  "Reject pixels whose second-best disparity (> 1 px away) costs within this many percent\n"
                  "of the best; 0 off (default 5)")
      ->check(CLI::Range(0, 99));
  app->add_option("--lr-tolerance", f->lr_tolerance,
                  "Left-right check: largest disagreement with the right image's winner, pixels; -1 off\n"
                  "(default 1)")
      ->check(CLI::Range(-1, 1000));
  app->add_option("--speckle-size", f->speckle_size,
                  "Reject connected regions of at most this many pixels (speckles); 0 off (default 200)")
      ->check(CLI::Range(0, 1 << 24));
  app->add_option("--speckle-range", f->speckle_range,
                  "Largest disparity step between neighbours inside one region, pixels (default 1)")
      ->check(CLI::Range(0.0, 100.0));
  app->add_option("--hole-fill", f->hole_fill,
                  "What rejected pixels get: 'background' (the farther of the nearest known disparities in\n"
                  "the row) or 'none' (left +inf) (default background)")
      ->check(CLI::IsMember({"none", "background"}));
  app->add_option("--levels", f->levels,
                  "Coarse pyramid levels above the full image; -1 automatic (until the coarsest searches at\n"
                  "most 64 disparities), 0 a single full-range level (default -1)")
      ->check(CLI::Range(-1, 6));
  app->add_option("--band", f->band, "Disparities searched per pixel on the finer levels, multiple of 16 (default 16)")
      ->check(CLI::IsMember({16, 32, 48, 64, 96, 128}));
  app->add_option("--threads", f->threads,
                  "Worker threads (image strips; results do not depend on it); 0: all cores (default 0)")
      ->check(CLI::Range(0, 256))
      ->capture_default_str();
  app->add_option("--truth", f->truth,
                  "Ground-truth disparity to score against: PFM (inf unknown) or 8/16-bit PNG whose value /\n"
                  "--truth-scale is the disparity, 0 unknown (Middlebury's Aloe: scale 1)")
      ->check(CLI::ExistingFile);
  app->add_option("--truth-scale", f->truth_scale, "PNG truth value per pixel of disparity (default 1)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app->add_option("--bad-threshold", f->bad_threshold,
                  "Error above which a pixel is bad (Middlebury bad-N), pixels (default 2; 1 for half-size\n"
                  "data)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app->add_flag("--quiet", f->quiet, "Print only the JSON line");
  depth->needs("--rig");
  ply->needs("--rig");
  app->footer(
      "Example (Middlebury Aloe from scripts/fetch_samples.sh):\n"
      "  raven disparity --left data/opencv-samples/aloeL.jpg --right data/opencv-samples/aloeR.jpg \\\n"
      "      --max-disparity 255 --out aloe.pfm --png aloe.png --truth data/opencv-samples/aloeGT.png\n"
      "Exit status: 0 success; 1 unreadable or mismatched input, or a write failure (one line on\n"
      "stderr naming the file); 2 bad usage.");
  c.run = [f] { return RunDisparity(*f); };
  return c;
}

}  // namespace raven::cli
