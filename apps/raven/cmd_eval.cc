// raven eval: scores one or two detections files against ground truth the way
// the thesis does (4.4 confidence in detection, 4.5 relative errors) and
// writes REPORT_DIR/metrics.json, the plots as PNG and report.html.
#include <filesystem>
#include <iostream>
#include <memory>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "commands.h"
#include "raven/eval/evaluate.h"
#include "raven/eval/options.h"
#include "raven/eval/outputs.h"
#include "raven/eval/plots.h"
#include "raven/io/records.h"

namespace raven::cli {
namespace {

namespace fs = std::filesystem;

struct EvalFlags {
  std::string truth;
  std::vector<std::string> detections;
  std::vector<std::string> names;
  std::string out;
  std::vector<std::string> targets;
  int window = 5;
  double disparity_tolerance_px = 1.0;
  double containment = 0.5;
  double box_margin_px = 1.0;
  std::string correspondence = "disparity";
  bool no_plots = false;
  bool quiet = false;
};

std::string JoinLabels(const std::vector<std::string>& labels) {
  std::string out;
  for (const std::string& l : labels) out += (out.empty() ? "" : ", ") + l;
  return out;
}

// Pipeline names: --name when given, else the detections file stems, made
// distinct so that the side-by-side table can tell them apart.
std::vector<std::string> PipelineNames(const EvalFlags& f) {
  if (!f.names.empty()) return f.names;
  std::vector<std::string> names;
  std::set<std::string> used;
  for (const std::string& path : f.detections) {
    std::string stem = fs::path(path).stem().string();
    if (stem.empty()) stem = "detections";
    std::string name = stem;
    for (int n = 2; used.count(name); ++n) name = stem + "-" + std::to_string(n);
    used.insert(name);
    names.push_back(name);
  }
  return names;
}

int RunEval(const EvalFlags& f) {
  eval::EvalOptions options;
  options.target_labels = f.targets;
  options.window_half_width = f.window;
  options.disparity_tolerance_px = f.disparity_tolerance_px;
  options.containment = f.containment;
  options.box_margin_px = f.box_margin_px;
  options.correspondence = eval::ParseCorrespondence(f.correspondence);
  if (const std::string e = options.Check(); !e.empty()) throw std::invalid_argument(e);

  // The readers' messages already name file:line: field; they pass through
  // unchanged (main() prints them on one line).
  const std::vector<TruthFrame> truth = ReadTruthFile(f.truth);
  if (truth.empty()) throw std::runtime_error(f.truth + ": no frames");
  try {
    eval::ValidateTruth(truth);
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(f.truth + ": " + e.what());
  }
  // A --targets label that never occurs is almost always a typo; scoring
  // nothing for it silently would look like a result.
  std::set<std::string> labels_in_truth;
  for (const TruthFrame& frame : truth)
    for (const TruthObject& o : frame.objects) labels_in_truth.insert(o.label);
  for (const std::string& label : f.targets)
    if (!labels_in_truth.count(label))
      throw std::runtime_error(f.truth + ": --targets label '" + label + "' does not occur in the truth");

  const std::vector<std::string> names = PipelineNames(f);
  std::vector<eval::PipelineReport> pipelines;
  for (size_t i = 0; i < f.detections.size(); ++i) {
    const std::vector<DetectionFrame> detections = ReadDetectionsFile(f.detections[i]);
    eval::PipelineReport p{names[i], f.detections[i], {}};
    try {
      p.report = eval::Evaluate(truth, detections, options);
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(f.detections[i] + ": " + e.what());
    }
    pipelines.push_back(std::move(p));
  }
  if (pipelines.front().report.targets.empty()) {
    throw std::runtime_error(
        f.truth + ": no target objects (targets: " +
        (f.targets.empty() ? "every label except " + JoinLabels(options.clutter_labels)
                           : JoinLabels(f.targets)) +
        ")");
  }

  const fs::path out_dir = f.out;
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (!fs::is_directory(out_dir))
    throw std::runtime_error(f.out + ": cannot create folder" + (ec ? ": " + ec.message() : ""));

  eval::WriteMetricsJson(out_dir / "metrics.json", pipelines, f.truth);

  std::vector<eval::PlotFile> plots;
  std::string plot_note;
  if (f.no_plots) {
    plot_note = "Plots skipped (--no-plots).";
  } else {
    try {
      const eval::PlotResult result = eval::WritePlots(pipelines, out_dir);
      if (!result.gnuplot_found) {
        plot_note = "Plots skipped: gnuplot is not installed (Debian package gnuplot).";
        std::cerr << "raven eval: warning: gnuplot not found on PATH, plots skipped "
                     "(install the Debian package gnuplot)\n";
      }
      plots = result.files;
    } catch (const std::exception& e) {
      // Still leave a report that shows the numbers, then fail.
      eval::WriteReportHtml(out_dir / "report.html", pipelines, f.truth, {},
                            std::string("Plots failed: ") + e.what());
      throw;
    }
  }
  eval::WriteReportHtml(out_dir / "report.html", pipelines, f.truth, plots, plot_note);

  if (!f.quiet) {
    std::cout << eval::FormatTable(pipelines);
    std::cout << "wrote " << (out_dir / "metrics.json").string() << ", "
              << (out_dir / "report.html").string() << " and " << plots.size() << " plots\n";
  }
  return 0;
}

}  // namespace

Command AddEvalCommand(CLI::App& root) {
  auto flags = std::make_shared<EvalFlags>();
  Command c;
  CLI::App* app = root.add_subcommand(
      "eval",
      "Score detections against ground truth the way the thesis does (Formwalt 2000, 4.4-4.5).\n"
      "Per target (every truth label except pole, building, tree unless --targets): confidence in\n"
      "detection = the share of the frames in a window of 2*WINDOW+1 around each frame (among those\n"
      "the target is in the truth) in which it was detected, i.e. some detection box lies on it\n"
      "(>= CONTAINMENT of the box inside the truth box grown by BOX_MARGIN px; each block of a\n"
      "blocked target counts) and has the right disparity (within TOLERANCE px). Phantoms: boxes\n"
      "on no truth object (clutter such as trees absorbs boxes too). Errors of detected targets:\n"
      "x, y, z, range relative to the straight-line distance D, width and height relative to the\n"
      "true size. Everything against normalized distance D / sqrt(true width * true height) and D\n"
      "in metres. Writes OUT/metrics.json, OUT/report.html and PNG plots (gnuplot), and prints a\n"
      "table (two --detections: side by side).");
  c.app = app;
  app->add_option("--truth", flags->truth, "Ground truth, truth.jsonl of a sequence folder (CONTRACT.md)")
      ->required()
      ->check(CLI::ExistingFile);
  app->add_option("--detections", flags->detections,
                  "Detections file(s) written by 'raven run --out' (one, or two to compare pipelines\n"
                  "side by side: --detections A.jsonl --detections B.jsonl)")
      ->required()
      ->check(CLI::ExistingFile);
  app->add_option("--name", flags->names,
                  "Name of each pipeline in the table, plots and metrics.json, in the order of\n"
                  "--detections (default: the detections file's stem)");
  app->add_option("--out", flags->out, "Report folder, created if missing (metrics.json, report.html, *.png)")
      ->required();
  app->add_option("--targets", flags->targets,
                  "Comma-separated truth labels that are targets (default: every label except the\n"
                  "clutter labels pole, building, tree)")
      ->delimiter(',');
  app->add_option("--window", flags->window,
                  "Half-width of the confidence window in frames; the window holds 2*N+1 frames\n"
                  "(default 5: the thesis's eleven-point interval)")
      ->check(CLI::Range(0, 10000))
      ->capture_default_str();
  app->add_option("--disparity-tolerance-px", flags->disparity_tolerance_px,
                  "Largest |disparity error| in pixels that is still a correct correspondence\n"
                  "(default 1: the thesis's one-pixel proper correspondence, Figure 4.6)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app->add_option("--containment", flags->containment,
                  "Least share (0, 1] of a detection box's area inside a truth box (grown by\n"
                  "--box-margin-px) for the detection to be on that object (default 0.5)")
      ->check(CLI::Validator(
          [](std::string& s) -> std::string {
            try {
              size_t used = 0;
              const double v = std::stod(s, &used);
              if (used == s.size() && v > 0 && v <= 1) return {};
            } catch (const std::exception&) {
            }
            return "must be a number in (0, 1], got " + s;
          },
          "(0,1]"))
      ->capture_default_str();
  app->add_option("--box-margin-px", flags->box_margin_px,
                  "Pixels each truth box is grown by on every side before the containment test\n"
                  "(default 1: blurred edges of far targets only a few pixels wide)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app->add_option("--correspondence", flags->correspondence,
                  "How correspondence is judged: 'disparity' compares disparity_px with the truth;\n"
                  "'range' compares d_true * z_true / z_det, for pipelines whose disparity_px is in\n"
                  "rectified pixels (default disparity)")
      ->check(CLI::IsMember({"disparity", "range"}))
      ->capture_default_str();
  app->add_flag("--no-plots", flags->no_plots, "Do not draw the PNG plots (metrics.json and report.html still)");
  app->add_flag("--quiet", flags->quiet, "Do not print the table on stdout");
  app->footer(
      "Exit status: 0 success; 1 bad input (missing or malformed file: one line naming file:line);\n"
      "2 bad usage. Without gnuplot on PATH the plots are skipped with a warning.");
  // Counts that CLI11 cannot express per option are usage errors too (exit 2).
  app->callback([flags] {
    if (flags->detections.size() > 2)
      throw CLI::ValidationError("--detections", "at most two files, got " +
                                                     std::to_string(flags->detections.size()));
    if (!flags->names.empty() && flags->names.size() != flags->detections.size())
      throw CLI::ValidationError("--name", "give one per --detections (" +
                                               std::to_string(flags->detections.size()) + "), got " +
                                               std::to_string(flags->names.size()));
    if (flags->names.size() == 2 && flags->names[0] == flags->names[1])
      throw CLI::ValidationError("--name", "the two names must differ");
    for (const std::string& name : flags->names)
      if (name.empty()) throw CLI::ValidationError("--name", "empty name");
    for (const std::string& label : flags->targets)
      if (label.empty()) throw CLI::ValidationError("--targets", "empty label");
  });
  c.run = [flags] { return RunEval(*flags); };
  return c;
}

}  // namespace raven::cli
