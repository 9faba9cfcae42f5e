#include "raven/recognition/recognition_eval.h"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "raven/eval/plots.h"
#include "raven/io/atomic_file.h"
#include "raven/recognition/object_recognizer.h"
#include "raven/sim/noise.h"
#include "raven/sim/sign_drawing.h"

namespace raven::recognition {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr double kInf = std::numeric_limits<double>::infinity();

std::string Num(double v, const char* format = "%g") {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, format, v);
  return buffer;
}

std::vector<std::string> AllSigns() {
  std::vector<std::string> all = sim::LibrarySignLabels();
  for (const std::string& d : sim::DistractorSignLabels()) all.push_back(d);
  return all;
}

bool InLibrarySet(const std::string& sign) {
  for (const std::string& l : sim::LibrarySignLabels())
    if (l == sign) return true;
  return false;
}

// Per-image outcome of one method: the label index given (-1 none), in the
// method's own label order.
struct Outcome {
  std::vector<int> label;  // per test image
  std::vector<std::string> labels;
  double us_per_object = 0;
};

MethodReport Summarise(const std::string& name, const std::string& description, const Outcome& outcome,
                       const std::vector<SignView>& tests, const RecognitionEvalOptions& options) {
  MethodReport m;
  m.name = name;
  m.description = description;
  m.us_per_object = outcome.us_per_object;
  for (const std::string& sign : AllSigns())
    for (double d : options.distances_m) {
      EvalCell c;
      c.sign = sign;
      c.distance_m = d;
      c.in_library = InLibrarySet(sign);
      m.cells.push_back(c);
    }
  for (size_t i = 0; i < tests.size(); ++i) {
    const SignView& t = tests[i];
    EvalCell* cell = nullptr;
    for (EvalCell& c : m.cells)
      if (c.sign == t.params.label && c.distance_m == t.params.distance_m) cell = &c;
    if (!cell) throw std::logic_error("evaluation: test image of an unknown cell");
    ++cell->images;
    const int given = outcome.label[i];
    if (given < 0) {
      ++cell->unlabelled;
      if (!cell->in_library) ++cell->correct;
    } else if (outcome.labels[given] == t.params.label) {
      ++cell->correct;
    } else {
      ++cell->wrong_label;
    }
  }
  return m;
}

ThresholdCurve MakeCurve(const std::string& label, const std::string& method, double chosen,
                         const std::vector<double>& margin, const std::vector<SignView>& tests) {
  ThresholdCurve c;
  c.label = label;
  c.method = method;
  c.chosen = chosen;
  std::vector<double> pos, neg;
  double top = 2.0 * chosen;
  for (size_t i = 0; i < tests.size(); ++i) {
    const bool own = tests[i].params.label == label;
    (own ? pos : neg).push_back(margin[i]);
    if (own && std::isfinite(margin[i])) top = std::max(top, 1.1 * margin[i]);
  }
  top = std::min(top, 4.0 * chosen);
  for (double v : pos) c.at_chosen.misses += v > chosen ? 1 : 0;
  for (double v : neg) c.at_chosen.false_alarms += v <= chosen ? 1 : 0;
  c.at_chosen.threshold = chosen;
  const ThresholdChoice best = ChooseThreshold(pos, neg, 0.5);
  c.best_threshold = best.threshold;
  c.best_mistakes = best.misses + best.false_alarms;
  constexpr int kSteps = 200;
  for (int s = 0; s <= kSteps; ++s) {
    CurvePoint p;
    p.threshold = top * s / kSteps;
    for (double v : pos) p.misses += v > p.threshold ? 1 : 0;
    for (double v : neg) p.false_alarms += v <= p.threshold ? 1 : 0;
    c.points.push_back(p);
  }
  return c;
}

// Runs one nominal-frequency library over the test set: outcomes, timing
// and the margins per label (for the curves).
Outcome RunNominal(ObjectRecognizer& recognizer, const std::vector<SignView>& tests,
                   std::vector<std::vector<double>>* margins) {
  Outcome o;
  o.labels = recognizer.library().labels;
  o.label.resize(tests.size());
  Recognition r;
  // Warm-up: the first call sizes the buffers.
  recognizer.Recognize(tests.front().image, tests.front().box, r);
  double total_us = 0.0;
  for (size_t i = 0; i < tests.size(); ++i) {
    const auto start = std::chrono::steady_clock::now();
    recognizer.Recognize(tests[i].image, tests[i].box, r);
    total_us += std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start).count();
    o.label[i] = r.label_index;
  }
  o.us_per_object = total_us / tests.size();
  if (margins) {
    margins->assign(o.labels.size(), std::vector<double>(tests.size(), kInf));
    LabelMargins m;
    for (size_t i = 0; i < tests.size(); ++i) {
      recognizer.Margins(tests[i].image, tests[i].box, m);
      for (size_t t = 0; t < o.labels.size(); ++t) (*margins)[t][i] = m.margin[t];
    }
  }
  return o;
}

// ---- gnuplot files (eval::ScratchDir, eval::GnuplotQuote, eval::RunGnuplotScript) ----

std::string SafeName(const std::string& label) {
  std::string out;
  for (char c : label)
    out += (std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_') ? c : '_';
  return out.empty() ? "_" : out;
}

json CellJson(const EvalCell& c) {
  return {{"sign", c.sign},         {"distance_m", c.distance_m}, {"in_library", c.in_library},
          {"images", c.images},     {"correct", c.correct},       {"unlabelled", c.unlabelled},
          {"wrong_label", c.wrong_label}};
}

}  // namespace

std::string RecognitionEvalOptions::Check() const {
  if (distances_m.empty()) return "distances_m: empty";
  for (double d : distances_m)
    if (!(d >= 0.5 && d <= 500.0)) return "distances_m: each must be in [0.5, 500], got " + Num(d);
  if (images_per_sign < 1 || images_per_sign > 10000)
    return "images_per_sign: must be in [1, 10000], got " + std::to_string(images_per_sign);
  if (!(max_rotation_deg >= 0.0 && max_rotation_deg <= 90.0)) return "max_rotation_deg: must be in [0, 90]";
  if (!(min_illumination > 0.0 && max_illumination >= min_illumination && max_illumination <= 4.0))
    return "min_illumination, max_illumination: need 0 < min <= max <= 4";
  if (!(noise_sigma >= 0.0 && noise_sigma <= 64.0)) return "noise_sigma: must be in [0, 64]";
  if (!(min_blur_sigma_px >= 0.0 && max_blur_sigma_px >= min_blur_sigma_px && max_blur_sigma_px <= 10.0))
    return "min_blur_sigma_px, max_blur_sigma_px: need 0 <= min <= max <= 10";
  if (!(box_jitter_px >= 0.0 && box_jitter_px <= 8.0)) return "box_jitter_px: must be in [0, 8]";
  if (seed == views.seed) return "seed: must differ from views.seed (test images are not training views)";
  if (const std::string e = views.Check(); !e.empty()) return "views." + e;
  if (const std::string e = build.Check(); !e.empty()) return "build." + e;
  if (const std::string e = camera.Check(); !e.empty()) return "camera." + e;
  return {};
}

int MethodReport::Misses(double distance_m) const {
  int n = 0;
  for (const EvalCell& c : cells)
    if (c.in_library && c.distance_m == distance_m) n += c.images - c.correct;
  return n;
}

int MethodReport::FalseAlarms(double distance_m) const {
  int n = 0;
  for (const EvalCell& c : cells)
    if (c.distance_m == distance_m) n += c.wrong_label;
  // A distractor given any label is counted in wrong_label (its own label
  // is never in the library).
  return n;
}

int MethodReport::MaxMissesPerSign(double distance_m) const {
  int worst = 0;
  for (const EvalCell& c : cells)
    if (c.in_library && c.distance_m == distance_m) worst = std::max(worst, c.images - c.correct);
  return worst;
}

int MethodReport::DistractorImages() const {
  int n = 0;
  for (const EvalCell& c : cells)
    if (!c.in_library) n += c.images;
  return n;
}

int MethodReport::DistractorsRejected() const {
  int n = 0;
  for (const EvalCell& c : cells)
    if (!c.in_library) n += c.correct;
  return n;
}

const MethodReport* RecognitionEvalReport::Find(const std::string& name) const {
  for (const MethodReport& m : methods)
    if (m.name == name) return &m;
  return nullptr;
}

std::vector<SignView> RenderTestSet(const RecognitionEvalOptions& options) {
  if (const std::string e = options.Check(); !e.empty()) throw std::invalid_argument("recognition eval: " + e);
  std::vector<SignView> tests;
  const std::vector<std::string> signs = AllSigns();
  for (size_t s = 0; s < signs.size(); ++s)
    for (size_t d = 0; d < options.distances_m.size(); ++d) {
      std::mt19937_64 rng(sim::DeriveSeed(options.seed, 0x7e57 + s, d));
      for (int i = 0; i < options.images_per_sign; ++i) {
        SignViewParams p;
        p.label = signs[s];
        p.distance_m = options.distances_m[d];
        p.rotation_deg = sim::UniformRange(rng, -options.max_rotation_deg, options.max_rotation_deg);
        p.illumination = sim::UniformRange(rng, options.min_illumination, options.max_illumination);
        p.noise_sigma = options.noise_sigma;
        p.blur_sigma_px = sim::UniformRange(rng, options.min_blur_sigma_px, options.max_blur_sigma_px);
        p.offset_x_px = sim::Uniform01(rng);
        p.offset_y_px = sim::Uniform01(rng);
        p.box_jitter_px = options.box_jitter_px;
        p.seed = rng();
        tests.push_back(RenderSignView(p, options.camera));
      }
    }
  return tests;
}

RecognitionEvalReport EvaluateSignRecognition(const RecognitionEvalOptions& options, const ObjectLibrary* library) {
  if (const std::string e = options.Check(); !e.empty()) throw std::invalid_argument("recognition eval: " + e);
  RecognitionEvalReport report;
  report.options = options;
  report.library_labels = sim::LibrarySignLabels();
  report.distractor_labels = sim::DistractorSignLabels();

  const std::vector<SignView> tests = RenderTestSet(options);
  // The views are needed to build the library and for the baseline only.
  const bool need_views = !library || options.baseline;
  const std::vector<LabelledImage> images =
      need_views ? AsLabelledImages(RenderSignViewSet(options.views, options.camera)) : std::vector<LabelledImage>{};

  ObjectLibrary built;
  if (!library) built = BuildLibrary(images, options.build);
  const ObjectLibrary& lib = library ? *library : built;
  for (const std::string& l : report.library_labels)
    if (lib.LabelIndex(l) < 0) throw std::invalid_argument("recognition eval: the library has no label '" + l + "'");
  report.library_views = static_cast<int>(lib.views.size());

  // Nominal frequency, both threshold modes.
  for (const ThresholdMode mode : {ThresholdMode::kPerScale, ThresholdMode::kSingle}) {
    RecognizerOptions ro;
    ro.mode = mode;
    ObjectRecognizer recognizer(lib, ro);
    std::vector<std::vector<double>> margins;
    const Outcome o = RunNominal(recognizer, tests, &margins);
    const std::string name = mode == ThresholdMode::kSingle ? "nf-single" : "nf-per-scale";
    const std::string description =
        std::string("nominal frequency (") + SignaturePlanesName(lib.signature.planes) + "), " +
        (mode == ThresholdMode::kSingle ? "one threshold per sign (4.6)" : "thresholds per frequency scale (5.2)");
    report.methods.push_back(Summarise(name, description, o, tests, options));
    for (const std::string& label : report.library_labels) {
      const int t = lib.LabelIndex(label);
      // Margins are in units of the trained thresholds (1 = as trained).
      report.curves.push_back(MakeCurve(label, name, 1.0, margins[t], tests));
    }
  }
  if (!library && options.thesis_ablation) {
    LibraryBuildOptions thesis = options.build;
    thesis.signature.planes = SignaturePlanes::kGray;
    thesis.signature.chromaticity = false;
    ObjectRecognizer recognizer(BuildLibrary(images, thesis));
    const Outcome o = RunNominal(recognizer, tests, nullptr);
    report.methods.push_back(Summarise("nf-gray-F-only-" + ThresholdModeName(recognizer.mode()),
                                       "nominal frequency of the grayscale alone (the thesis's signature), " +
                                           ThresholdModeName(recognizer.mode()) + " thresholds",
                                       o, tests, options));
  }
  if (options.baseline) {
    NccBaseline ncc(images);
    Outcome o;
    o.labels = ncc.labels();
    o.label.resize(tests.size());
    double total_us = 0.0;
    ncc.Classify(tests.front().image, tests.front().box);
    for (size_t i = 0; i < tests.size(); ++i) {
      const auto start = std::chrono::steady_clock::now();
      o.label[i] = ncc.Classify(tests[i].image, tests[i].box).label_index;
      total_us += std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start).count();
    }
    o.us_per_object = total_us / tests.size();
    report.methods.push_back(Summarise("ncc",
                                       "NCC template matching (cv::matchTemplate TM_CCOEFF_NORMED, 16x16 colour), "
                                       "one threshold per sign",
                                       o, tests, options));
    std::vector<double> corr;
    std::vector<std::vector<double>> margins(o.labels.size(), std::vector<double>(tests.size(), kInf));
    for (size_t i = 0; i < tests.size(); ++i) {
      ncc.LabelCorrelations(tests[i].image, tests[i].box, corr);
      for (size_t t = 0; t < corr.size(); ++t) margins[t][i] = 1.0 - corr[t];
    }
    for (const std::string& label : report.library_labels) {
      const int t = static_cast<int>(std::find(o.labels.begin(), o.labels.end(), label) - o.labels.begin());
      report.curves.push_back(MakeCurve(label, "ncc", ncc.thresholds()[t], margins[t], tests));
    }
  }
  return report;
}

std::string MarkdownTable(const RecognitionEvalReport& r) {
  std::ostringstream out;
  const auto& d = r.options.distances_m;
  const int per_cell = r.options.images_per_sign;
  out << "| method |";
  for (double m : d) out << " " << Num(m) << " m misses | " << Num(m) << " m false alarms |";
  out << " worst sign at " << Num(d.back()) << " m | distractors rejected | us/object |\n|---|";
  for (size_t i = 0; i < d.size(); ++i) out << "---|---|";
  out << "---|---|---|\n";
  for (const MethodReport& m : r.methods) {
    out << "| " << m.name << " |";
    for (double dist : d) out << " " << m.Misses(dist) << " / " << per_cell * r.library_labels.size() << " | "
                              << m.FalseAlarms(dist) << " |";
    const int dt = m.DistractorImages();
    out << " " << m.MaxMissesPerSign(d.back()) << " / " << per_cell << " | " << m.DistractorsRejected() << " / " << dt
        << " (" << Num(dt ? 100.0 * m.DistractorsRejected() / dt : 0.0, "%.1f") << " %) | "
        << Num(m.us_per_object, "%.1f") << " |\n";
  }
  return out.str();
}

std::string MarkdownDetail(const RecognitionEvalReport& r) {
  std::ostringstream out;
  out << "| method | sign | distance m | images | correct | no label | wrong label |\n|---|---|---|---|---|---|---|\n";
  for (const MethodReport& m : r.methods)
    for (const EvalCell& c : m.cells)
      out << "| " << m.name << " | " << c.sign << (c.in_library ? "" : " (not in library)") << " | " << Num(c.distance_m)
          << " | " << c.images << " | " << c.correct << " | " << c.unlabelled << " | " << c.wrong_label << " |\n";
  return out.str();
}

std::string MarkdownThresholds(const RecognitionEvalReport& r) {
  std::ostringstream out;
  out << "| sign | method | trained threshold: false alarms + misses | best threshold on the test images "
         "(thesis protocol) | its mistakes |\n|---|---|---|---|---|\n";
  for (const std::string& label : r.library_labels)
    for (const ThresholdCurve& c : r.curves)
      if (c.label == label)
        out << "| " << label << " | " << c.method << " | " << c.at_chosen.false_alarms << " + " << c.at_chosen.misses
            << " | " << Num(c.best_threshold, "%.3g") << " | " << c.best_mistakes << " |\n";
  return out.str();
}

std::vector<std::string> WriteRecognitionReport(const RecognitionEvalReport& r, const fs::path& out_dir,
                                                const RecognitionPlotOptions& plots) {
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (!fs::is_directory(out_dir)) throw std::runtime_error(out_dir.string() + ": cannot create folder");

  json j;
  j["distances_m"] = r.options.distances_m;
  j["images_per_sign"] = r.options.images_per_sign;
  j["seed"] = r.options.seed;
  j["library_views"] = r.library_views;
  j["library_labels"] = r.library_labels;
  j["distractor_labels"] = r.distractor_labels;
  j["conditions"] = {{"rotation_deg", {-r.options.max_rotation_deg, r.options.max_rotation_deg}},
                     {"illumination", {r.options.min_illumination, r.options.max_illumination}},
                     {"noise_sigma", r.options.noise_sigma},
                     {"blur_sigma_px", {r.options.min_blur_sigma_px, r.options.max_blur_sigma_px}},
                     {"box_jitter_px", r.options.box_jitter_px}};
  json methods = json::array();
  for (const MethodReport& m : r.methods) {
    json cells = json::array();
    for (const EvalCell& c : m.cells) cells.push_back(CellJson(c));
    json per_distance = json::array();
    for (double d : r.options.distances_m)
      per_distance.push_back({{"distance_m", d},
                              {"misses", m.Misses(d)},
                              {"false_alarms", m.FalseAlarms(d)},
                              {"max_misses_per_sign", m.MaxMissesPerSign(d)}});
    methods.push_back({{"name", m.name},
                       {"description", m.description},
                       {"us_per_object", m.us_per_object},
                       {"per_distance", per_distance},
                       {"distractor_images", m.DistractorImages()},
                       {"distractors_rejected", m.DistractorsRejected()},
                       {"cells", cells}});
  }
  j["methods"] = methods;
  json curves = json::array();
  for (const ThresholdCurve& c : r.curves) {
    json points = json::array();
    for (const CurvePoint& p : c.points) points.push_back({p.threshold, p.false_alarms, p.misses});
    curves.push_back({{"label", c.label},
                      {"method", c.method},
                      {"chosen", c.chosen},
                      {"chosen_false_alarms", c.at_chosen.false_alarms},
                      {"chosen_misses", c.at_chosen.misses},
                      {"test_optimum", c.best_threshold},
                      {"test_optimum_mistakes", c.best_mistakes},
                      {"points_threshold_false_alarms_misses", points}});
  }
  j["curves"] = curves;
  WriteFileAtomically(out_dir / "metrics.json", j.dump(1) + "\n");
  WriteFileAtomically(out_dir / "table.md",
                      MarkdownTable(r) + "\n" + MarkdownThresholds(r) + "\n" + MarkdownDetail(r));

  std::vector<std::string> written;
  const std::string gnuplot = eval::FindExecutable(plots.gnuplot);
  if (gnuplot.empty() || r.curves.empty()) return written;
  eval::ScratchDir temp(out_dir, ".raven-recognition-plots");
  std::ostringstream gp;
  gp << "# Written by raven library eval: threshold characteristics (thesis Figures 4.32-4.36).\n"
     << "set terminal pngcairo size 1200,420 noenhanced font 'sans,10'\n"
     << "set grid\nset key top center\nset ylabel 'images'\n";
  std::vector<std::string> planned;
  int file_number = 0;
  for (const std::string& label : r.library_labels) {
    std::vector<const ThresholdCurve*> mine;
    for (const ThresholdCurve& c : r.curves)
      if (c.label == label) mine.push_back(&c);
    if (mine.empty()) continue;
    const std::string png = "thresholds_" + SafeName(label) + ".png";
    gp << "\nset output " << eval::GnuplotQuote((temp.path() / png).string()) << "\n"
       << "set multiplot layout 1," << mine.size() << " title "
       << eval::GnuplotQuote("Threshold characteristics of " + label + " signs (" +
                std::to_string(r.options.images_per_sign * r.options.distances_m.size()) + " of its images, " +
                "false alarms over all other test images)")
       << "\n";
    for (const ThresholdCurve* c : mine) {
      // (Built with += : GCC 12 warns falsely (-Wrestrict) on "lit" + string&&.)
      std::string name = "c";
      name += std::to_string(file_number++);
      name += ".dat";
      const fs::path data = temp.path() / name;
      std::ofstream out(data);
      out << "# threshold false_alarms misses\n";
      for (const CurvePoint& p : c->points) out << Num(p.threshold, "%.9g") << ' ' << p.false_alarms << ' ' << p.misses << '\n';
      out.close();
      if (!out) throw std::runtime_error(data.string() + ": write failed");
      const std::string xlabel = c->method == "ncc" ? "threshold (1 - NCC)"
                                                    : "threshold scale (1 = as trained by leave-one-out)";
      gp << "set title " << eval::GnuplotQuote(c->method) << "\nset xlabel " << eval::GnuplotQuote(xlabel) << "\n"
         << "set arrow 1 from " << Num(c->chosen, "%.9g") << ", graph 0 to " << Num(c->chosen, "%.9g")
         << ", graph 1 nohead dt 2 lc rgb '#555555'\n"
         << "plot " << eval::GnuplotQuote(data.string()) << " using 1:2 with steps lw 2 lc rgb '#D55E00' title 'false alarms', "
         << eval::GnuplotQuote(data.string()) << " using 1:3 with steps lw 2 lc rgb '#0072B2' title 'missed detections', "
         << "NaN with lines dt 2 lc rgb '#555555' title 'chosen (leave-one-out)'\n"
         << "unset arrow 1\n";
    }
    gp << "unset multiplot\nset output\n";
    planned.push_back(png);
  }
  const fs::path script = temp.path() / "thresholds.gp";
  {
    std::ofstream out(script);
    out << gp.str();
    out.close();
    if (!out) throw std::runtime_error(script.string() + ": write failed");
  }
  eval::RunGnuplotScript(gnuplot, script, temp.path() / "gnuplot.log", plots.timeout_s);
  for (const std::string& png : planned) {
    fs::rename(temp.path() / png, out_dir / png, ec);
    if (ec) throw std::runtime_error((out_dir / png).string() + ": cannot write: " + ec.message());
    written.push_back(png);
  }
  return written;
}

}  // namespace raven::recognition
