// raven demo: the whole job on built-in data, in one command. Simulates a
// drive with exact ground truth (raven::sim::Simulate), runs the
// RavenVision pipeline over it (raven::RunPipeline), scores the detections
// the way the thesis does (raven::eval, 4.4-4.5) and prints the summary.
// Nothing here that `raven simulate`, `raven run` and `raven eval` do not
// also do; it only chains them with the defaults and one output folder.
// Like the thesis's rig (4.5), the demo's is calibrated before it drives:
// the cross-hair set-up is rendered through the same cameras, `raven
// calibrate crosshair` fits the view-angle models, and the drive is ranged
// with the calibrated rig (--calibration none ranges with the nominal one).
//
// OUT holds only what the demo writes, and the demo replaces only that:
//   OUT/raven-demo.json   marks the folder as the demo's (what was run, the summary)
//   OUT/calibration/      the cross-hair calibration sequence (CONTRACT sequence folder)
//   OUT/calibrated-rig.yml the rig with the fitted view-angle models (CONTRACT rig file)
//   OUT/sequence/         the simulated sequence folder (CONTRACT)
//   OUT/detections.jsonl  the pipeline's detections (CONTRACT "Detections")
//   OUT/annotated.mp4     the right image with the object windows and ranges
//   OUT/report/           metrics.json, report.html, the PNG plots
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "commands.h"
#include "raven/calibration/simulated_crosshair.h"
#include "raven/eval/evaluate.h"
#include "raven/eval/outputs.h"
#include "raven/eval/plots.h"
#include "raven/io/atomic_file.h"
#include "raven/io/records.h"
#include "raven/io/rig_file.h"
#include "raven/pipeline/raven_pipeline.h"
#include "raven/pipeline/runner.h"
#include "raven/sim/scenario.h"
#include "raven/sim/simulate.h"
#include "raven/source/stereo_source.h"

namespace raven::cli {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// The entries of OUT that the demo owns. Everything else in OUT is left
// alone, even with --force.
constexpr const char* kMarker = "raven-demo.json";
constexpr const char* kSequence = "sequence";
constexpr const char* kDetections = "detections.jsonl";
constexpr const char* kVideo = "annotated.mp4";
constexpr const char* kReport = "report";
constexpr const char* kCalibration = "calibration";
constexpr const char* kCalibratedRig = "calibrated-rig.yml";
// The marker's "tool" value: what tells a previous demo folder from any
// other folder.
constexpr const char* kMarkerTool = "raven demo";

struct DemoFlags {
  std::string out = "out/demo";
  std::string scenario = "raven";
  int frames = 0;  // 0: the scenario's
  uint64_t seed = 1;
  std::string calibration = "crosshair";
  bool force = false, quiet = false;
};

std::string PathText(const fs::path& p) { return p.lexically_normal().string(); }

double SecondsSince(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// True when dir holds a marker written by an earlier `raven demo`.
bool IsDemoFolder(const fs::path& dir) {
  std::error_code ec;
  if (!fs::is_regular_file(dir / kMarker, ec)) return false;
  std::ifstream in(dir / kMarker);
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, /*allow_exceptions=*/false);
  return j.is_object() && j.contains("tool") && j["tool"] == kMarkerTool;
}

// Makes OUT ready: created when missing; refused when it exists and is
// neither empty nor a previous demo folder (unless force); the demo's own
// previous outputs removed, so that a failed run never leaves old and new
// results side by side. The sequence folder is left for Simulate, which
// replaces it whole.
void PrepareOutFolder(const fs::path& out, bool force) {
  std::error_code ec;
  if (fs::exists(out, ec)) {
    if (!fs::is_directory(out, ec)) throw std::runtime_error(out.string() + ": exists and is not a folder");
    if (!fs::is_empty(out, ec) && !IsDemoFolder(out) && !force)
      throw std::runtime_error(out.string() + ": exists, is not empty and is not a previous demo folder (no " +
                               kMarker + "); choose another --out, or --force to write the demo into it");
  } else {
    fs::create_directories(out, ec);
    if (!fs::is_directory(out, ec))
      throw std::runtime_error(out.string() + ": cannot create folder" + (ec ? ": " + ec.message() : ""));
  }
  for (const char* name : {kDetections, kVideo, kReport, kCalibration, kCalibratedRig}) {
    fs::remove_all(out / name, ec);
    if (ec) throw std::runtime_error((out / name).string() + ": cannot remove the previous output: " + ec.message());
  }
}

int RunDemo(const DemoFlags& f, bool frames_given) {
  sim::SimulationOptions sim_options = sim::ScenarioOptions(f.scenario);
  if (frames_given) sim_options.frames = f.frames;
  sim_options.seed = f.seed;
  // Combinations the validators cannot see (crosshair needs exactly 60
  // frames) are usage errors, as in `raven simulate`.
  if (const std::string e = sim_options.Check(); !e.empty()) {
    std::cerr << "raven demo: " << e << " (see 'raven demo --help')\n";
    return 2;
  }

  const fs::path out = fs::path(f.out).lexically_normal();
  const fs::path sequence = out / kSequence, detections = out / kDetections, video = out / kVideo,
                 report_dir = out / kReport, calibration_dir = out / kCalibration,
                 calibrated_rig = out / kCalibratedRig;
  const bool calibrate = f.calibration == "crosshair";
  PrepareOutFolder(out, f.force);

  nlohmann::json marker = {{"tool", kMarkerTool},
                           {"complete", false},
                           {"scenario", sim_options.scenario},
                           {"width", sim_options.width},
                           {"height", sim_options.height},
                           {"frames", sim_options.frames},
                           {"seed", sim_options.seed},
                           {"calibration", f.calibration}};
  // Written first, so that a demo stopped half-way is still recognised as
  // one and can be replaced by the next.
  WriteFileAtomically(out / kMarker, marker.dump(2) + "\n");

  const bool tty = ::isatty(STDERR_FILENO) == 1;
  const int stages = calibrate ? 5 : 4;
  int stage_number = 0;
  auto stage = [&](const std::string& line) {
    ++stage_number;
    if (!f.quiet)
      std::cerr << "raven demo: [" << stage_number << "/" << stages << "] " << line << "\n" << std::flush;
  };
  sim::ProgressCallback sim_progress;
  if (!f.quiet && tty) {
    sim_progress = [](int done, int total) {
      std::fprintf(stderr, "\rframe %d/%d", done, total);
      if (done == total) std::fputc('\n', stderr);
      std::fflush(stderr);
    };
  }
  sim::SimulateOutputOptions sim_output;
  sim_output.force = true;  // OUT/sequence is the demo's own (PrepareOutFolder checked OUT), as is OUT/calibration

  // The rig is calibrated before it drives (thesis 4.5): the cross-hair
  // targets through the same cameras, the view-angle models fitted to them
  // (as 'raven calibrate crosshair', its default polynomial model).
  std::optional<calibration::CrosshairCalibrationResult> calibrated;
  double calibration_seconds = 0;
  if (calibrate) {
    const auto t_cal = Clock::now();
    stage("calibrate: the cross-hair set-up (4.5, " +
          std::to_string(calibration::CrosshairSetupFor(sim_options).frames) +
          " targets at 1.5-3 m) through the same cameras -> " + calibration_dir.string() + ", " +
          calibrated_rig.string());
    try {
      calibrated = calibration::CalibrateSimulatedRig(sim_options, calibration_dir.string(), {}, sim_progress);
    } catch (const std::runtime_error& e) {
      throw std::runtime_error(std::string(e.what()) + " (--calibration none ranges with the nominal rig)");
    }
    WriteRigFile(calibrated_rig.string(), calibrated->rig);
    calibration_seconds = SecondsSince(t_cal);
    marker["calibration_errors"] = {
        {"targets", calibrated->after.targets},
        {"before", {{"x", calibrated->before.x}, {"y", calibrated->before.y}, {"z", calibrated->before.z}}},
        {"after", {{"x", calibrated->after.x}, {"y", calibrated->after.y}, {"z", calibrated->after.z}}}};
  }

  // The drive, with its ground truth.
  stage("simulate: scenario " + sim_options.scenario + ", " + std::to_string(sim_options.width) + "x" +
        std::to_string(sim_options.height) + ", " + std::to_string(sim_options.frames) + " frames -> " +
        sequence.string());
  const sim::SimulationResult simulated = sim::Simulate(sim_options, sequence.string(), sim_output, sim_progress);

  // The pipeline over the sequence, with the calibrated rig (or the one the
  // sequence records: the rated view angles, no correction).
  stage("run: RavenVision pipeline (default options, " +
        (calibrate ? "the calibrated rig " + calibrated_rig.string() : std::string("the nominal rig")) +
        ") -> " + detections.string() + ", " + video.string());
  const Rig rig = calibrate ? calibrated->rig : ReadRigFile((sequence / "rig.yml").string());
  SourceOptions source_options;
  source_options.expected_size = cv::Size(rig.image_width, rig.image_height);
  std::unique_ptr<StereoSource> source = OpenSequenceFolder(sequence.string(), source_options);
  RavenPipeline pipeline(rig, RavenPipelineOptions{});
  RunOptions run_options;
  run_options.detections_path = detections.string();
  run_options.video_path = video.string();
  RunWarning warning = [&](const std::string& line) {
    if (!f.quiet) std::cerr << "raven demo: warning: " << line << "\n";
  };
  const auto t_run = Clock::now();
  const RunSummary run = RunPipeline(*source, pipeline, run_options, {}, warning);
  const double run_seconds = SecondsSince(t_run);
  if (!run.end_reason.empty()) throw std::runtime_error(sequence.string() + ": source ended early: " + run.end_reason);
  if (run.frames_processed == 0) throw std::runtime_error(sequence.string() + ": no frame could be processed");

  // Scores against the truth (default tolerances, the thesis's).
  const fs::path truth_path = sequence / "truth.jsonl";
  stage("eval: against " + truth_path.string() + " -> " + (report_dir / "metrics.json").string());
  const std::vector<TruthFrame> truth = ReadTruthFile(truth_path.string());
  const std::vector<DetectionFrame> detected = ReadDetectionsFile(detections.string());
  std::vector<eval::PipelineReport> pipelines;
  pipelines.push_back({"raven", detections.string(), eval::Evaluate(truth, detected, eval::EvalOptions{})});
  if (pipelines.front().report.targets.empty())
    throw std::runtime_error(truth_path.string() + ": no target objects to score");
  std::error_code ec;
  fs::create_directories(report_dir, ec);
  if (!fs::is_directory(report_dir))
    throw std::runtime_error(report_dir.string() + ": cannot create folder" + (ec ? ": " + ec.message() : ""));
  eval::WriteMetricsJson(report_dir / "metrics.json", pipelines, truth_path.string());

  // The plots and the page that shows them.
  stage("report: plots (gnuplot) and " + (report_dir / "report.html").string());
  std::string plot_note;
  eval::PlotResult plots;
  try {
    plots = eval::WritePlots(pipelines, report_dir);
    if (!plots.gnuplot_found) {
      plot_note = "Plots skipped: gnuplot is not installed (Debian package gnuplot).";
      std::cerr << "raven demo: warning: gnuplot not found on PATH, plots skipped "
                   "(install the Debian package gnuplot)\n";
    }
  } catch (const std::exception& e) {
    // Leave a page with the numbers, then fail as `raven eval` does.
    eval::WriteReportHtml(report_dir / "report.html", pipelines, truth_path.string(), {},
                          std::string("Plots failed: ") + e.what());
    throw;
  }
  eval::WriteReportHtml(report_dir / "report.html", pipelines, truth_path.string(), plots.files, plot_note);

  marker["complete"] = true;
  marker["frames_processed"] = run.frames_processed;
  marker["frames_skipped"] = run.frames_skipped;
  marker["detections"] = run.detections;
  marker["latency_ms"] = {{"median", run.latency_ms_median}, {"p95", run.latency_ms_p95}, {"max", run.latency_ms_max}};
  marker["seconds"] = {{"calibrate", calibration_seconds}, {"simulate", simulated.total_seconds}, {"run", run_seconds}};
  WriteFileAtomically(out / kMarker, marker.dump(2) + "\n");

  std::cout << eval::FormatTable(pipelines);
  std::printf(
      "pipeline latency per frame: median %.3f ms, p95 %.3f ms (%lld frames, %lld detections); wrote "
      "%s/ (simulated sequence + truth), %s, %s, %s/ (metrics.json, report.html, %zu plots)\n",
      run.latency_ms_median, run.latency_ms_p95, static_cast<long long>(run.frames_processed),
      static_cast<long long>(run.detections), PathText(sequence).c_str(), PathText(detections).c_str(),
      PathText(video).c_str(), PathText(report_dir).c_str(), plots.files.size());
  if (calibrated)
    std::printf("rig calibrated on %d cross-hair targets (4.5): their x/y/z errors %.2f/%.2f/%.2f %% with the "
                "nominal rig, %.2f/%.2f/%.2f %% calibrated; wrote %s\n",
                calibrated->after.targets, 100 * calibrated->before.x, 100 * calibrated->before.y,
                100 * calibrated->before.z, 100 * calibrated->after.x, 100 * calibrated->after.y,
                100 * calibrated->after.z, PathText(calibrated_rig).c_str());
  std::fflush(stdout);
  return 0;
}

}  // namespace

Command AddDemoCommand(CLI::App& root) {
  auto flags = std::make_shared<DemoFlags>();
  Command c;
  CLI::App* app = root.add_subcommand(
      "demo",
      "The whole job on built-in data, in one command: calibrate the rig the way the thesis does\n"
      "(4.5: the cross-hair targets through the same cameras, as 'raven calibrate crosshair'),\n"
      "simulate a drive with exact ground truth (as 'raven simulate --scenario raven': 160x120,\n"
      "poor optics, misalignment, noise; the rig drives from ~60 m to ~3 m up to a parked SUV past\n"
      "five road signs), run the RavenVision pipeline over it with the calibrated rig\n"
      "(as 'raven run', default options: contrast features -> histogram zooming ->\n"
      "feature group correspondence -> depth mapping), score the detections against the truth the\n"
      "way the thesis does (as 'raven eval': confidence in detection 4.4, relative x/y/z/range/\n"
      "width/height errors 4.5), and print the summary table and the pipeline's latency.");
  c.app = app;
  app->footer(
      "Writes, in OUT:\n"
      "  calibration/       the cross-hair calibration sequence (60 frames, its own sensor noise)\n"
      "  calibrated-rig.yml the rig with the fitted view-angle models (alpha/beta, polynomial)\n"
      "  sequence/          the simulated sequence folder: rig.yml, left/, right/, truth.jsonl,\n"
      "                     scenario.json (CONTRACT 'Stereo sequence folder')\n"
      "  detections.jsonl   one JSON line per frame: boxes [x, y, w, h] in right-image pixels,\n"
      "                     disparity_px, position_m [x, y, z] and size_m [w, h] in metres\n"
      "  annotated.mp4      the right image with the object windows and their ranges\n"
      "  report/            metrics.json, report.html and the PNG plots (gnuplot)\n"
      "  raven-demo.json    marks OUT as a demo folder: what was run and the summary\n"
      "A second demo into the same OUT replaces these and touches nothing else there. An OUT that\n"
      "exists, is not empty and has no raven-demo.json is refused (exit 1) unless --force.\n"
      "Progress goes to stderr (--quiet silences it); the table and one line with the latency\n"
      "(median and 95th percentile, milliseconds per frame) and the output paths go to stdout.\n"
      "Frame: origin at the right camera, x right, y up, z forward, metres.\n"
      "Example: raven demo --out out/demo && xdg-open out/demo/report/report.html");

  app->add_option("--out", flags->out, "Output folder OUT (default out/demo), created if missing");
  app->add_option("--scenario", flags->scenario,
                  "Simulated scenario, as in 'raven simulate --help': ideal | raven | hd | crosshair "
                  "(default raven)")
      ->check(CLI::IsMember(sim::ScenarioNames()));
  auto* frames = app->add_option("--frames", flags->frames,
                                 "Frames to simulate; the drive keeps its start and end distances "
                                 "(default: the scenario's, 60; crosshair: exactly 60)")
                     ->check(CLI::Range(1, 100000));
  app->add_option("--seed", flags->seed,
                  "Random seed of the simulation: placement jitter, textures, sensor noise (default 1)");
  app->add_option("--calibration", flags->calibration,
                  "How the drive is ranged: crosshair (default) calibrates the rig first (thesis 4.5)\n"
                  "and ranges with calibrated-rig.yml; none ranges with the nominal rig the sequence\n"
                  "records (rated view angles, no distortion correction: z errors several times larger)")
      ->check(CLI::IsMember({"crosshair", "none"}));
  app->add_flag("--force", flags->force,
                "Write into OUT even when it is not empty and not a previous demo folder (its sequence/,\n"
                "calibration/, calibrated-rig.yml, detections.jsonl, annotated.mp4 and report/ are replaced;\n"
                "nothing else is touched)");
  app->add_flag("--quiet", flags->quiet, "No progress lines on stderr");

  c.run = [flags, frames]() -> int { return RunDemo(*flags, frames->count() > 0); };
  return c;
}

}  // namespace raven::cli
