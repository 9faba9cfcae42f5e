// raven calibrate crosshair | chessboard | report: the thesis's cross-hair
// calibration (4.5, eq. 4-1, Table 4.1, 4.5.1) and OpenCV's chessboard
// stereo calibration, writing rig.yml (CONTRACT "Registration and
// calibration"). A thin layer over raven::calibration.
#include <cstdint>
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "commands.h"
#include "size_text.h"
#include "raven/calibration/calibration_report.h"
#include "raven/calibration/chessboard_calibration.h"
#include "raven/calibration/crosshair_calibration.h"
#include "raven/calibration/synthetic_chessboard.h"
#include "raven/io/atomic_file.h"
#include "raven/io/rig_file.h"
#include "raven/sim/scenario.h"

namespace raven::cli {
namespace {

using namespace raven::calibration;

struct CalibrateFlags {
  // crosshair + report
  std::string sequence;
  std::string model = "poly";
  int degree = 3;
  int bands = 2;
  bool alpha_right_only = false;
  double search_radius = 0.2;
  double min_contrast = 25.0;
  std::string samples_csv;
  // chessboard
  std::string images;
  std::string board;
  double square_m = 1.0;
  std::string distortion = "radial-tangential";
  bool fix_intrinsic = false;
  double outlier_factor = 2.5;
  // render-chessboard
  std::string scenario = "raven";
  int pairs = 40;
  uint64_t seed = 1;
  double render_square_m = 0.12;
  // report
  std::string chessboard_rig;
  std::string report_json;
  bool no_loo = false;
  // all
  std::string out;
};

CrosshairModel ParseModel(const std::string& name) {
  if (name == "linear") return CrosshairModel::kLinear;
  if (name == "range") return CrosshairModel::kRangeBands;
  if (name == "opencv") return CrosshairModel::kOpenCv;
  return CrosshairModel::kPolynomial;
}

DistortionModel ParseDistortion(const std::string& name) {
  if (name == "radial") return DistortionModel::kRadial;
  if (name == "rational") return DistortionModel::kRational;
  return DistortionModel::kRadialTangential;
}

std::optional<cv::Size> ParseBoard(const std::string& text) {
  const std::optional<std::pair<int, int>> wh = ParseWxH(text, 2);
  if (!wh) return std::nullopt;
  return cv::Size(wh->first, wh->second);
}

nlohmann::json ErrorsJson(const RelativeErrors& e) { return {{"x", e.x}, {"y", e.y}, {"z", e.z}}; }

std::string Fixed(double v, int digits) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(digits);
  s << v;
  return s.str();
}

void AddSequenceFlags(CLI::App* app, CalibrateFlags& f) {
  app->add_option("--sequence", f.sequence,
                  "Sequence folder DIR (CONTRACT): DIR/rig.yml (the nominal rig), DIR/left/, "
                  "DIR/right/ (frames paired by name) and DIR/truth.jsonl giving each frame's "
                  "single target, label 'crosshair', with its surveyed centre position_m "
                  "(metres, origin at the right camera, x right, y up, z forward). 'raven "
                  "simulate --scenario crosshair' writes one.")
      ->required()
      ->check(CLI::ExistingDirectory);
  app->add_option("--degree", f.degree,
                  "Degree of the polynomial alpha(u, v), beta(u, v) models (4.5.1's non-linear "
                  "model); 3 = the lowest that follows barrel distortion (default 3)")
      ->check(CLI::Range(1, 7));
  app->add_option("--bands", f.bands,
                  "Disparity bands of the range-dependent first-order models (4.5.1), about "
                  "equal target counts each (default 2)")
      ->check(CLI::Range(1, 16));
  app->add_flag("--alpha-right-only", f.alpha_right_only,
                "Fit alpha on the right image's targets only (default: both images' targets "
                "pooled, as the thesis's identical cameras allow; beta always uses the right image)");
  app->add_option("--search-radius", f.search_radius,
                  "Look for each cross within this fraction of the image width around where the "
                  "nominal rig projects its surveyed position; 0 = the whole image (default 0.2)")
      ->check(CLI::Range(0.0, 2.0));
  app->add_option("--min-contrast", f.min_contrast,
                  "Weakest accepted cross: darkness of its faintest arm below the card, 8-bit "
                  "grey levels (default 25)")
      ->check(CLI::Range(1.0, 254.0));
}

CrosshairSequenceOptions SequenceOptions(const CalibrateFlags& f) {
  CrosshairSequenceOptions o;
  o.search_radius_fraction = f.search_radius;
  o.extraction.min_contrast = f.min_contrast;
  return o;
}

CrosshairFitOptions FitOptions(const CalibrateFlags& f) {
  CrosshairFitOptions o;
  o.polynomial_degree = f.degree;
  o.range_bands = f.bands;
  o.alpha_from_both_cameras = !f.alpha_right_only;
  return o;
}

CrosshairSequence ReadSequence(const CalibrateFlags& f) {
  CrosshairSequence sequence = ReadCrosshairSequence(f.sequence, SequenceOptions(f));
  for (const std::string& why : sequence.skipped)
    std::cerr << "raven calibrate: skipped " << why << "\n";
  if (sequence.samples.size() < 2)
    throw std::runtime_error(f.sequence + "/truth.jsonl: only " +
                             std::to_string(sequence.samples.size()) +
                             " usable cross-hair targets (need at least 2; see the skipped frames "
                             "above)");
  return sequence;
}

int RunCrosshair(const CalibrateFlags& f) {
  const CrosshairSequence sequence = ReadSequence(f);
  if (!f.samples_csv.empty()) {
    std::ostringstream csv;
    csv << "frame,id,x_m,y_m,z_m,u_right,v_right,u_left,v_left\n";
    csv.precision(10);
    for (const CrosshairSample& s : sequence.samples)
      csv << s.frame << "," << s.id << "," << s.position_m.x() << "," << s.position_m.y() << ","
          << s.position_m.z() << "," << s.right_px.x << "," << s.right_px.y << "," << s.left_px.x
          << "," << s.left_px.y << "\n";
    WriteFileAtomically(f.samples_csv, csv.str());
  }
  CrosshairCalibrationOptions options;
  options.fit = FitOptions(f);
  options.model = ParseModel(f.model);
  const CrosshairCalibrationResult r = CalibrateCrosshair(sequence.rig, sequence.samples, options);
  WriteRigFile(f.out, r.rig);

  const CrosshairModels& m = r.models;
  std::printf("cross-hair targets: %zu of %d frames\n", sequence.samples.size(), sequence.frames);
  std::printf("alpha = %.5f u %+.4f deg (RMS %.3f deg), beta = %.5f v %+.4f deg (RMS %.3f deg)\n",
              m.alpha_linear.model.slope_deg_per_px, m.alpha_linear.model.intercept_deg,
              m.alpha_linear.rms_deg, m.beta_linear.model.slope_deg_per_px,
              m.beta_linear.model.intercept_deg, m.beta_linear.rms_deg);
  std::printf("effective view angles (eq. 4-1): alpha_max %.3f deg, beta_max(0) %.3f deg "
              "(%.3f deg for eq. 3-12 as printed); nominal %.1f x %.1f deg\n",
              m.effective_alpha_max_deg, m.effective_beta_max_deg,
              m.effective_beta_max_printed_deg, sequence.rig.hfov_deg, sequence.rig.vfov_deg);
  if (r.opencv) std::printf("OpenCV model from the targets: RMS %.3f px\n", r.opencv->rms_px);
  std::printf("relative errors x/y/z: before %.2f/%.2f/%.2f %%, after (%s) %.2f/%.2f/%.2f %%\n",
              100 * r.before.x, 100 * r.before.y, 100 * r.before.z, f.model.c_str(),
              100 * r.after.x, 100 * r.after.y, 100 * r.after.z);
  std::printf("wrote %s\n", f.out.c_str());
  const nlohmann::json summary{{"targets", r.after.targets},
                               {"before", ErrorsJson(r.before)},
                               {"after", ErrorsJson(r.after)}};
  std::printf("%s\n", summary.dump().c_str());
  return 0;
}

int RunChessboard(const CalibrateFlags& f) {
  ChessboardOptions options;
  options.board = *ParseBoard(f.board);
  options.square_m = f.square_m;
  options.distortion = ParseDistortion(f.distortion);
  options.refine_intrinsics = !f.fix_intrinsic;
  options.outlier_factor = f.outlier_factor;
  if (const std::string e = options.Check(); !e.empty()) throw CLI::ValidationError("--board", e);
  const ChessboardImageList images = ListChessboardPairs(f.images);
  for (const std::string& file : images.unpaired)
    std::cerr << "raven calibrate: ignored " << file << " (no partner with the same digits)\n";
  const ChessboardResult r = CalibrateChessboard(images, options);
  WriteRigFile(f.out, r.rig);
  for (const ChessboardPairReport& p : r.pairs) {
    if (p.used)
      std::printf("pair %s: rms left %.3f right %.3f px, epipolar %.3f px\n", p.key.c_str(),
                  p.rms_left_px, p.rms_right_px, p.epipolar_px);
    else
      std::printf("pair %s: not used: %s\n", p.key.c_str(), p.reason.c_str());
  }
  std::printf("per-camera RMS left %.3f right %.3f px; stereo RMS %.3f px; epipolar %.3f px "
              "after rectification (OpenCV stereo_calib's measure: %.3f px)\n",
              r.rms_left_px, r.rms_right_px, r.rms_px, r.epipolar_px, r.sample_epipolar_px);
  std::printf("baseline %s %s, right camera %.1f x %.1f deg, distortion %s\n",
              Fixed(r.rig.baseline_m, 4).c_str(), f.square_m == 1.0 ? "square units" : "m",
              r.rig.hfov_deg, r.rig.vfov_deg, ToString(options.distortion));
  std::printf("wrote %s\n", f.out.c_str());
  const nlohmann::json summary{
      {"pairs_used", r.pairs_used}, {"rms_px", r.rms_px}, {"epipolar_px", r.epipolar_px}};
  std::printf("%s\n", summary.dump().c_str());
  return 0;
}

int RunReport(const CalibrateFlags& f) {
  const CrosshairSequence sequence = ReadSequence(f);
  CalibrationReportOptions options;
  options.fit = FitOptions(f);
  options.cross_validate = !f.no_loo;
  if (!f.chessboard_rig.empty()) {
    options.chessboard_rig = ReadRigFile(f.chessboard_rig);
    if (!options.chessboard_rig->calibration)
      throw std::runtime_error(f.chessboard_rig + ": M1: missing (not a chessboard calibration)");
    const Rig& board = *options.chessboard_rig;
    if (board.image_width != sequence.rig.image_width ||
        board.image_height != sequence.rig.image_height)
      throw std::runtime_error(f.chessboard_rig + ": image_width/image_height: " +
                               std::to_string(board.image_width) + "x" +
                               std::to_string(board.image_height) + ", the sequence is " +
                               std::to_string(sequence.rig.image_width) + "x" +
                               std::to_string(sequence.rig.image_height));
  }
  const CalibrationReport report = BuildCalibrationReport(sequence.rig, sequence.samples, options);
  const std::string text = FormatCalibrationReport(report);
  if (!f.out.empty()) WriteFileAtomically(f.out, text);
  if (!f.report_json.empty())
    WriteFileAtomically(f.report_json, CalibrationReportJson(report).dump(2) + "\n");
  std::fputs(text.c_str(), stdout);
  return 0;
}

int RunRenderChessboard(const CalibrateFlags& f) {
  SyntheticChessboardOptions options;
  options.pairs = f.pairs;
  options.seed = f.seed;
  options.square_m = f.render_square_m;
  const sim::SimulationOptions scenario = sim::ScenarioOptions(f.scenario);
  const SyntheticChessboardResult r = RenderChessboardPairs(scenario, options, f.out);
  std::printf("rendered %d chessboard pairs (%dx%d inner corners, %.3f m squares, %d poses "
              "drawn) through the %s scenario's true cameras -> %s\n",
              r.pairs, options.board.width, options.board.height, options.square_m,
              r.poses_tried, f.scenario.c_str(), f.out.c_str());
  std::printf("next: raven calibrate chessboard --images %s --board %dx%d --square-m %g --out "
              "RIG.yml\n",
              f.out.c_str(), options.board.width, options.board.height, options.square_m);
  return 0;
}

}  // namespace

Command AddCalibrateCommand(CLI::App& root) {
  auto flags = std::make_shared<CalibrateFlags>();
  CalibrateFlags& f = *flags;
  Command c;
  CLI::App* app = root.add_subcommand(
      "calibrate",
      "Calibrate the stereo rig and write rig.yml: the thesis's cross-hair procedure (4.5) or\n"
      "OpenCV's chessboard stereo calibration; 'report' reproduces the thesis's Table 4.1;\n"
      "'render-chessboard' makes chessboard pairs of a simulated rig.");
  app->require_subcommand(1);
  c.app = app;

  CLI::App* crosshair = app->add_subcommand(
      "crosshair",
      "The thesis's cross-hair calibration (4.5, Figures 4.11-4.13, eq. 4-1). Each frame of\n"
      "DIR shows one black cross on a white card at a surveyed position; the cross is reduced\n"
      "to a single point in each image (its bars' centre lines measured to ~0.1 px and\n"
      "intersected), the true view angles alpha (column) and beta (row) of the targets are\n"
      "fitted by least squares, and rig.yml is written with the first-order models\n"
      "alpha_model / beta_model (CONTRACT; the thesis's correction), hfov_deg / vfov_deg set\n"
      "to the effective view angles of eq. 4-1, and the model chosen by --model, which is\n"
      "what 'raven run' then ranges with. Prints the fits, then as its last line\n"
      "{\"targets\": n, \"before\": {\"x\",\"y\",\"z\"}, \"after\": {...}}: mean |error| / straight-line\n"
      "distance of the targets ranged with the ideal model (nominal rig.yml) and with the\n"
      "written rig, fractions.");
  AddSequenceFlags(crosshair, f);
  crosshair->add_option("--out", f.out, "Rig file to write (RIG.yml, written atomically)")
      ->required();
  crosshair
      ->add_option("--model", f.model,
                   "What the written rig ranges with besides the CONTRACT's linear models:\n"
                   "  poly    polynomial alpha(u, v), beta(u, v) of --degree (keys alpha_poly,\n"
                   "          beta_poly): the most accurate view-angle model (default)\n"
                   "  linear  only the first-order models of the thesis (alpha_model, beta_model)\n"
                   "  range   first-order models per disparity band (key range_models, --bands)\n"
                   "  opencv  OpenCV's camera model fitted to the targets as known 3-D points\n"
                   "          (M1..T: 'raven run' then undistorts and rectifies)")
      ->check(CLI::IsMember({"poly", "linear", "range", "opencv"}));
  crosshair->add_option("--samples", f.samples_csv,
                        "Also write the extracted targets as CSV (frame, id, true x,y,z in m, "
                        "right and left pixel of the cross centre)");

  CLI::App* chessboard = app->add_subcommand(
      "chessboard",
      "Stereo calibration from chessboard pairs (OpenCV): findChessboardCorners, cornerSubPix\n"
      "(window scaled to the imaged squares), calibrateCamera per camera, stereoCalibrate,\n"
      "stereoRectify; writes M1 D1 M2 D2 R T (camera 1 = left) with the image size, baseline\n"
      "|T| and the right camera's view angles into rig.yml; 'raven run' then undistorts and\n"
      "rectifies with them. Pairs whose per-view error is far above the others' are dropped\n"
      "and the calibration redone. Prints each pair's errors, then as its last line\n"
      "{\"pairs_used\": n, \"rms_px\": e, \"epipolar_px\": m}: stereoCalibrate's RMS reprojection\n"
      "error and the mean |row difference| of corresponding corners after rectification.");
  chessboard
      ->add_option("--images", f.images,
                   "Folder with left*.png|jpg and right*.png|jpg, paired by the digits in their "
                   "names (OpenCV's sample naming: left01.jpg + right01.jpg)")
      ->required()
      ->check(CLI::ExistingDirectory);
  chessboard
      ->add_option("--board", f.board,
                   "Inner corners of the board, per row x per column, e.g. 9x6 (OpenCV's sample)")
      ->required()
      ->check(CLI::Validator(
          [](std::string& s) -> std::string {
            const auto b = ParseBoard(s);
            if (!b) return "expected COLSxROWS of inner corners, e.g. 9x6, got '" + s + "'";
            if (b->width < 2 || b->height < 2) return "at least 2x2 inner corners, got '" + s + "'";
            if (b->width == b->height) return "a square board is ambiguous in orientation: '" + s + "'";
            return {};
          },
          "WxH"));
  chessboard
      ->add_option("--square-m", f.square_m,
                   "Side of one square, metres: the scale of T and baseline_m (default 1 = "
                   "square units; give the real size for ranging in metres)")
      ->check(CLI::PositiveNumber);
  chessboard->add_option("--out", f.out, "Rig file to write (RIG.yml, written atomically)")
      ->required();
  chessboard
      ->add_option("--distortion", f.distortion,
                   "Lens model: radial (k1 k2), radial-tangential (k1 k2 p1 p2 k3, default), "
                   "rational (k1..k6 p1 p2, for wide-angle lenses)")
      ->check(CLI::IsMember({"radial", "radial-tangential", "rational"}));
  chessboard->add_flag("--fix-intrinsic", f.fix_intrinsic,
                       "stereoCalibrate keeps each camera's own calibration and fits only R, T "
                       "(default: refines everything jointly, measured better)");
  chessboard
      ->add_option("--outlier-factor", f.outlier_factor,
                   "Drop pairs whose per-view RMS exceeds this times the median, then "
                   "recalibrate once; 0 = keep every pair (default 2.5)")
      ->check(CLI::Validator(
          [](std::string& s) -> std::string {
            try {
              const double v = std::stod(s);
              if (v == 0 || v >= 1) return {};
            } catch (const std::exception&) {
            }
            return "must be 0 or a number >= 1, got '" + s + "'";
          },
          "F"));

  CLI::App* report = app->add_subcommand(
      "report",
      "The thesis's Table 4.1 reproduced on a cross-hair sequence: relative x, y, z errors of\n"
      "the targets (mean |error| / straight-line distance, %) ranged with the ideal model\n"
      "(eq. 3-12 as printed and as corrected), with the effective view angles of eq. 4-1, the\n"
      "thesis's first-order models, range-dependent and polynomial models (4.5.1) and\n"
      "OpenCV's full camera model (from the targets as known 3-D points and, with\n"
      "--chessboard-rig, from a chessboard calibration); every fitted model also cross-\n"
      "validated leaving one target out. Prints the table as Markdown.");
  AddSequenceFlags(report, f);
  report->add_option("--chessboard-rig", f.chessboard_rig,
                     "A rig.yml with M1..T from 'raven calibrate chessboard' of the same cameras: "
                     "adds its row")
      ->check(CLI::ExistingFile);
  report->add_option("--out", f.out, "Also write the Markdown report to this file (atomically)");
  report->add_option("--json", f.report_json,
                     "Also write the report as JSON (fractions) to this file (atomically)");
  report->add_flag("--no-loo", f.no_loo, "Skip the leave-one-target-out cross-validation");

  CLI::App* render = app->add_subcommand(
      "render-chessboard",
      "Render chessboard stereo pairs through a simulated rig's TRUE cameras (the scenario's\n"
      "lens distortion, left-sensor misalignment, blur and noise; what scenario.json records)\n"
      "as left01.png + right01.png ..., so that the simulated rig can be calibrated by\n"
      "'raven calibrate chessboard' like a real one. Board: 9x6 inner corners, posed 1.8-2.6 m\n"
      "in front of the rig (where a 0.5 m baseline sees it whole in both images), turned up to\n"
      "35 degrees.");
  const auto names = sim::ScenarioNames();
  render->add_option("--scenario", f.scenario,
                     "Whose cameras: a 'raven simulate' scenario (default raven; crosshair has the "
                     "same optics)")
      ->check(CLI::IsMember(names));
  render->add_option("--out", f.out, "Folder to write the pairs into (created)")->required();
  render->add_option("--pairs", f.pairs, "Board poses to render (default 40: fewer leave the calibrated camera frame up to ~0.5 deg off)")
      ->check(CLI::Range(1, 99));
  render->add_option("--seed", f.seed, "Seed of the poses and the sensor noise (default 1)");
  render->add_option("--square-m", f.render_square_m,
                     "Side of one square, metres (default 0.12: 7-10 px at 160 px)")
      ->check(CLI::Range(0.001, 10.0));

  c.run = [flags, crosshair, chessboard, report, render]() -> int {
    if (crosshair->parsed()) return RunCrosshair(*flags);
    if (chessboard->parsed()) return RunChessboard(*flags);
    if (report->parsed()) return RunReport(*flags);
    if (render->parsed()) return RunRenderChessboard(*flags);
    return 2;
  };
  return c;
}

}  // namespace raven::cli
