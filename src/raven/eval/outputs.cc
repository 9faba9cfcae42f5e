#include "raven/eval/outputs.h"

#include <algorithm>
#include <cstdio>
#include <optional>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "raven/io/atomic_file.h"

namespace raven::eval {
namespace {

using nlohmann::json;

void RequirePipelines(const std::vector<PipelineReport>& pipelines, const char* what) {
  if (pipelines.empty()) throw std::invalid_argument(std::string(what) + ": no pipeline reports");
}

json Optional(const std::optional<double>& v) { return v ? json(*v) : json(nullptr); }

json OptionsJson(const EvalOptions& o) {
  return json{{"target_labels", o.target_labels},
              {"targets_rule", o.target_labels.empty() ? "every label not in clutter_labels"
                                                       : "the labels in target_labels"},
              {"clutter_labels", o.clutter_labels},
              {"window_half_width_frames", o.window_half_width},
              {"window_frames", 2 * o.window_half_width + 1},
              {"disparity_tolerance_px", o.disparity_tolerance_px},
              {"containment", o.containment},
              {"box_margin_px", o.box_margin_px},
              {"correspondence", CorrespondenceName(o.correspondence)}};
}

json StatsJson(const ErrorStats& s) {
  if (s.count == 0)
    return json{{"count", 0}, {"bias", nullptr}, {"mean_abs", nullptr}, {"rms", nullptr},
                {"median_abs", nullptr}};
  return json{{"count", s.count}, {"bias", s.bias}, {"mean_abs", s.mean_abs}, {"rms", s.rms},
              {"median_abs", s.median_abs}};
}

json SummaryJson(const DetectionSummary& s) {
  json errors = json::object();
  for (int k = 0; k < kNumErrorKinds; ++k) errors[ErrorKindName(k)] = StatsJson(s.errors[k]);
  return json{{"frames_present", s.frames_present},
              {"frames_selected", s.frames_selected},
              {"frames_detected", s.frames_detected},
              {"confidence", s.frames_present ? json(s.confidence) : json(nullptr)},
              {"errors", std::move(errors)}};
}

json SeriesJson(const TargetFrame& f) {
  json j{{"frame", f.frame},
         {"range_m", f.range_m},
         {"normalized_distance", Optional(f.normalized_distance)},
         {"selected", f.selected},
         {"detected", f.detected},
         {"detections_on", f.detections_on},
         {"confidence", f.confidence}};
  for (int k = 0; k < kNumErrorKinds; ++k) j[ErrorKindKey(k)] = Optional(f.errors[k]);
  return j;
}

json PipelineJson(const PipelineReport& p) {
  const EvalReport& r = p.report;
  json targets = json::array();
  for (const TargetResult& t : r.targets) {
    json series = json::array();
    for (const TargetFrame& f : t.frames) series.push_back(SeriesJson(f));
    json j = SummaryJson(t.summary);
    j["id"] = t.id;
    j["label"] = t.label;
    j["series"] = std::move(series);
    targets.push_back(std::move(j));
  }
  json labels = json::array();
  for (const LabelResult& l : r.labels) {
    json j = SummaryJson(l.summary);
    j["label"] = l.label;
    j["targets"] = l.targets;
    labels.push_back(std::move(j));
  }
  json per_frame = json::array();
  for (const auto& [frame, count] : r.phantoms.per_frame) per_frame.push_back(json::array({frame, count}));
  return json{
      {"name", p.name},
      {"detections", p.source},
      {"frames", {{"truth", r.truth_frames}, {"detections", r.detection_frames},
                  {"missing", r.missing_detection_frames}}},
      {"detections_count", {{"total", r.detections}, {"on_targets", r.detections_on_targets},
                            {"on_clutter", r.detections_on_clutter}, {"phantoms", r.phantoms.total}}},
      {"phantoms", {{"total", r.phantoms.total}, {"mean_per_frame", r.phantoms.mean_per_frame},
                    {"max_per_frame", r.phantoms.max_per_frame}, {"per_frame", std::move(per_frame)}}},
      {"latency_ms", {{"mean", Optional(r.mean_latency_ms)}, {"max", Optional(r.max_latency_ms)}}},
      {"overall", SummaryJson(r.overall)},
      {"labels", std::move(labels)},
      {"targets", std::move(targets)}};
}

// ---------------------------------------------------------------------------
// The summary table, shared by the text table and the HTML page.

constexpr int kTableErrorKinds[] = {kErrorX, kErrorY, kErrorZ, kErrorRange, kErrorWidth, kErrorHeight};

struct TableRow {
  std::string name;   // target id, label or "overall"
  std::string label;  // the target's label, "" for label and overall rows
  size_t frames = 0;  // (target, frame) pairs present
  bool is_total = false;
  // One entry per pipeline; nullptr where that pipeline has no such row.
  std::vector<const DetectionSummary*> summaries;
  std::vector<std::optional<double>> phantoms_per_frame;
};

const TargetResult* FindTarget(const EvalReport& r, const std::string& id) {
  for (const TargetResult& t : r.targets)
    if (t.id == id) return &t;
  return nullptr;
}

const LabelResult* FindLabel(const EvalReport& r, const std::string& label) {
  for (const LabelResult& l : r.labels)
    if (l.label == label) return &l;
  return nullptr;
}

// Rows hold pointers into the reports, which must outlive them.
std::vector<TableRow> TargetRows(const std::vector<const PipelineReport*>& pipelines) {
  std::vector<TableRow> rows;
  for (const TargetResult& t : pipelines.front()->report.targets) {
    TableRow row{t.id, t.label, t.summary.frames_present, false, {}, {}};
    for (const PipelineReport* p : pipelines) {
      const TargetResult* own = FindTarget(p->report, t.id);
      row.summaries.push_back(own ? &own->summary : nullptr);
      row.phantoms_per_frame.push_back(std::nullopt);
    }
    rows.push_back(std::move(row));
  }
  TableRow total{"overall", "", pipelines.front()->report.overall.frames_present, true, {}, {}};
  for (const PipelineReport* p : pipelines) {
    total.summaries.push_back(&p->report.overall);
    total.phantoms_per_frame.push_back(p->report.phantoms.mean_per_frame);
  }
  rows.push_back(std::move(total));
  return rows;
}

std::vector<TableRow> TargetRows(const std::vector<PipelineReport>& pipelines) {
  std::vector<const PipelineReport*> pointers;
  for (const PipelineReport& p : pipelines) pointers.push_back(&p);
  return TargetRows(pointers);
}

std::vector<TableRow> LabelRows(const std::vector<PipelineReport>& pipelines) {
  std::vector<TableRow> rows;
  for (const LabelResult& l : pipelines.front().report.labels) {
    TableRow row{l.label, std::to_string(l.targets), l.summary.frames_present, false, {}, {}};
    for (const PipelineReport& p : pipelines) {
      const LabelResult* own = FindLabel(p.report, l.label);
      row.summaries.push_back(own ? &own->summary : nullptr);
      row.phantoms_per_frame.push_back(std::nullopt);
    }
    rows.push_back(std::move(row));
  }
  return rows;
}

std::string Fixed(double v, int decimals) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*f", decimals, v);
  return buffer;
}

// The cells of one pipeline's column group: conf, six mean |errors| in per
// cent, phantoms per frame.
std::vector<std::string> PipelineCells(const DetectionSummary* s, const std::optional<double>& phantoms) {
  std::vector<std::string> cells;
  cells.push_back(s && s->frames_present ? Fixed(s->confidence, 3) : "-");
  for (int k : kTableErrorKinds)
    cells.push_back(s && s->errors[k].count ? Fixed(100.0 * s->errors[k].mean_abs, 2) : "-");
  cells.push_back(phantoms ? Fixed(*phantoms, 2) : "-");
  return cells;
}

std::vector<std::string> PipelineHeaders() {
  return {"conf", "|ex|%", "|ey|%", "|ez|%", "|er|%", "|ew|%", "|eh|%", "phant/f"};
}

std::string ToleranceLine(const EvalOptions& o) {
  std::ostringstream s;
  s << "tolerances: window " << 2 * o.window_half_width + 1 << " frames (+/-" << o.window_half_width
    << "), correspondence by " << CorrespondenceName(o.correspondence) << " within "
    << o.disparity_tolerance_px << " px, on = >= " << o.containment * 100
    << " % of the window inside the truth box grown by " << o.box_margin_px << " px";
  return s.str();
}

std::string PadRight(const std::string& s, size_t width) {
  return s.size() >= width ? s : s + std::string(width - s.size(), ' ');
}
std::string PadLeft(const std::string& s, size_t width) {
  return s.size() >= width ? s : std::string(width - s.size(), ' ') + s;
}

std::string HtmlEscape(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&#39;"; break;
      default: out += c;
    }
  }
  return out;
}

void HtmlTable(std::ostringstream& h, const std::vector<PipelineReport>& pipelines,
               const std::vector<TableRow>& rows, const std::string& first, const std::string& second) {
  const std::vector<std::string> headers = PipelineHeaders();
  h << "<table>\n<tr><th colspan=\"3\"></th>";
  for (const PipelineReport& p : pipelines)
    h << "<th class=\"group\" colspan=\"" << headers.size() << "\">" << HtmlEscape(p.name) << "</th>";
  h << "</tr>\n<tr><th class=\"text\">" << HtmlEscape(first) << "</th><th class=\"text\">"
    << HtmlEscape(second) << "</th><th>frames</th>";
  for (size_t i = 0; i < pipelines.size(); ++i)
    for (size_t c = 0; c < headers.size(); ++c)
      h << "<th" << (c == 0 ? " class=\"group\"" : "") << ">" << HtmlEscape(headers[c]) << "</th>";
  h << "</tr>\n";
  for (const TableRow& row : rows) {
    h << "<tr" << (row.is_total ? " class=\"total\"" : "") << "><td class=\"text\">"
      << HtmlEscape(row.name) << "</td><td class=\"text\">" << HtmlEscape(row.label) << "</td><td>"
      << row.frames << "</td>";
    for (size_t i = 0; i < pipelines.size(); ++i) {
      const std::vector<std::string> cells = PipelineCells(row.summaries[i], row.phantoms_per_frame[i]);
      for (size_t c = 0; c < cells.size(); ++c)
        h << "<td" << (c == 0 ? " class=\"group\"" : "") << ">" << HtmlEscape(cells[c]) << "</td>";
    }
    h << "</tr>\n";
  }
  h << "</table>\n";
}

}  // namespace

nlohmann::json MetricsJson(const std::vector<PipelineReport>& pipelines,
                           const std::string& truth_source) {
  RequirePipelines(pipelines, "MetricsJson");
  json summary = json::array();
  for (size_t i = 0; i < pipelines.size(); ++i) {
    for (const TableRow& row : TargetRows(std::vector<const PipelineReport*>{&pipelines[i]})) {
      json mean_abs = json::object();
      const DetectionSummary* s = row.summaries.front();
      for (int k = 0; k < kNumErrorKinds; ++k)
        mean_abs[ErrorKindName(k)] =
            s && s->errors[k].count ? json(s->errors[k].mean_abs) : json(nullptr);
      summary.push_back(json{{"pipeline", pipelines[i].name},
                             {"target", row.is_total ? json(nullptr) : json(row.name)},
                             {"label", row.is_total ? json(nullptr) : json(row.label)},
                             {"row", row.is_total ? "overall" : "target"},
                             {"frames", row.frames},
                             {"confidence", s && s->frames_present ? json(s->confidence) : json(nullptr)},
                             {"mean_abs_error", std::move(mean_abs)},
                             {"phantoms_per_frame", Optional(row.phantoms_per_frame.front())}});
    }
  }
  json out{{"tool", "raven eval"},
           {"truth", truth_source},
           {"units", {{"errors", "fractions: 0.05 is 5 %; x, y, z, range relative to the straight-line "
                                 "distance D = |position_true|, width and height to the true size"},
                      {"normalized_distance", "D / sqrt(true width * true height)"},
                      {"range_m", "D, metres"}}},
           {"options", OptionsJson(pipelines.front().report.options)},
           {"summary", std::move(summary)}};
  json list = json::array();
  for (const PipelineReport& p : pipelines) list.push_back(PipelineJson(p));
  out["pipelines"] = std::move(list);
  return out;
}

void WriteMetricsJson(const std::filesystem::path& path,
                      const std::vector<PipelineReport>& pipelines, const std::string& truth_source) {
  WriteFileAtomically(path, MetricsJson(pipelines, truth_source).dump(2) + "\n");
}

std::string FormatTable(const std::vector<PipelineReport>& pipelines) {
  RequirePipelines(pipelines, "FormatTable");
  const std::vector<TableRow> rows = TargetRows(pipelines);
  const std::vector<std::string> headers = PipelineHeaders();

  size_t name_width = std::string("target").size();
  size_t label_width = std::string("label").size();
  for (const TableRow& row : rows) {
    name_width = std::max(name_width, row.name.size());
    label_width = std::max(label_width, row.label.size());
  }
  constexpr size_t kFramesWidth = 7;
  std::vector<std::vector<std::vector<std::string>>> cells(rows.size());  // row, pipeline, cell
  std::vector<size_t> cell_width(headers.size());
  for (size_t c = 0; c < headers.size(); ++c) cell_width[c] = headers[c].size();
  for (size_t r = 0; r < rows.size(); ++r)
    for (size_t i = 0; i < pipelines.size(); ++i) {
      cells[r].push_back(PipelineCells(rows[r].summaries[i], rows[r].phantoms_per_frame[i]));
      for (size_t c = 0; c < headers.size(); ++c)
        cell_width[c] = std::max(cell_width[c], cells[r][i][c].size());
    }
  size_t group_width = 0;
  for (size_t c = 0; c < headers.size(); ++c) group_width += cell_width[c] + (c ? 2 : 0);

  std::ostringstream out;
  const std::string lead = PadRight("", name_width) + "  " + PadRight("", label_width) + "  " +
                           PadLeft("", kFramesWidth);
  if (pipelines.size() > 1 || pipelines.front().name.size() > 0) {
    std::string line = lead;
    for (const PipelineReport& p : pipelines) line += " | " + PadRight(p.name, group_width);
    while (!line.empty() && line.back() == ' ') line.pop_back();
    out << line << "\n";
  }
  {
    std::string line = PadRight("target", name_width) + "  " + PadRight("label", label_width) + "  " +
                       PadLeft("frames", kFramesWidth);
    for (size_t i = 0; i < pipelines.size(); ++i) {
      line += " |";
      for (size_t c = 0; c < headers.size(); ++c) line += (c ? "  " : " ") + PadLeft(headers[c], cell_width[c]);
    }
    out << line << "\n";
  }
  for (size_t r = 0; r < rows.size(); ++r) {
    std::string line = PadRight(rows[r].name, name_width) + "  " + PadRight(rows[r].label, label_width) +
                       "  " + PadLeft(std::to_string(rows[r].frames), kFramesWidth);
    for (size_t i = 0; i < pipelines.size(); ++i) {
      line += " |";
      for (size_t c = 0; c < headers.size(); ++c)
        line += (c ? "  " : " ") + PadLeft(cells[r][i][c], cell_width[c]);
    }
    out << line << "\n";
  }
  out << ToleranceLine(pipelines.front().report.options) << "\n";
  return out.str();
}

std::string ReportHtml(const std::vector<PipelineReport>& pipelines, const std::string& truth_source,
                       const std::vector<PlotFile>& plots, const std::string& plot_note) {
  RequirePipelines(pipelines, "ReportHtml");
  const EvalOptions& o = pipelines.front().report.options;
  std::ostringstream h;
  h << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
       "<title>raven eval report</title>\n<style>\n"
       "body{font-family:sans-serif;margin:2em;max-width:1400px;color:#222}\n"
       "table{border-collapse:collapse;margin:0.5em 0 1.5em 0}\n"
       "th,td{padding:0.2em 0.6em;text-align:right;border-bottom:1px solid #ddd}\n"
       "td.text,th.text{text-align:left}\n"
       ".group{border-left:2px solid #888}\n"
       "tr.total td{font-weight:bold;border-top:2px solid #888}\n"
       "figure{display:inline-block;margin:0.5em}\n"
       "figure img{max-width:640px;width:100%;border:1px solid #ccc}\n"
       "figcaption{font-size:90%;text-align:center}\n"
       "</style>\n</head>\n<body>\n"
       "<h1>raven eval report</h1>\n<p>Truth: <code>"
    << HtmlEscape(truth_source) << "</code></p>\n<ul>\n";
  for (const PipelineReport& p : pipelines)
    h << "<li><b>" << HtmlEscape(p.name) << "</b>: <code>" << HtmlEscape(p.source) << "</code></li>\n";
  h << "</ul>\n";

  h << "<h2>Tolerances</h2>\n<ul>\n"
    << "<li>Targets: "
    << HtmlEscape(o.target_labels.empty() ? "every label except the clutter labels" : "labels listed")
    << " (";
  const std::vector<std::string>& listed = o.target_labels.empty() ? o.clutter_labels : o.target_labels;
  for (size_t i = 0; i < listed.size(); ++i) h << (i ? ", " : "") << HtmlEscape(listed[i]);
  h << "). Every truth object, clutter included, absorbs detections: only a window on no object is a "
       "phantom.</li>\n"
    << "<li>On an object: at least " << o.containment * 100
    << " % of the detection window's area inside the truth box grown by " << o.box_margin_px
    << " px on each side (containment, not IoU, so that each block of a close target counts; "
       "the margin allows for blurred edges of 3-pixel far targets).</li>\n"
    << "<li>Correctly corresponded: |disparity error| &le; " << o.disparity_tolerance_px
    << " px, judged by " << CorrespondenceName(o.correspondence)
    << (o.correspondence == Correspondence::kRange ? " (d_eq = d_true &middot; z_true / z_det)" : "")
    << " (the thesis's one-pixel proper correspondence, Figure 4.6).</li>\n"
    << "<li>Confidence: share of the " << 2 * o.window_half_width + 1 << " frames (&plusmn;"
    << o.window_half_width
    << ") around each frame, among those in which the target is in the truth, in which it was "
       "detected (thesis 4.4). Blocking counts when a block is corresponded properly.</li>\n"
    << "<li>Errors (thesis 4.5): x, y, z and range relative to the straight-line distance D, width "
       "and height relative to the true size, measured on the corresponded window covering most of "
       "the target. Normalized distance = D / &radic;(true width &middot; true height).</li>\n"
    << "</ul>\n";

  h << "<h2>Summary</h2>\n<p>Mean confidence over the frames each target is present; mean absolute "
       "relative errors in per cent over the frames it was detected; phantoms per frame.</p>\n";
  HtmlTable(h, pipelines, TargetRows(pipelines), "target", "label");
  h << "<h2>Per label</h2>\n";
  HtmlTable(h, pipelines, LabelRows(pipelines), "label", "targets");

  h << "<h2>Frames and detections</h2>\n<table>\n<tr><th class=\"text\">pipeline</th><th>truth "
       "frames</th><th>detection frames</th><th>missing</th><th>detections</th><th>on targets</th>"
       "<th>on clutter</th><th>phantoms</th><th>phantoms/frame</th><th>max/frame</th>"
       "<th>latency ms (mean)</th><th>latency ms (max)</th></tr>\n";
  for (const PipelineReport& p : pipelines) {
    const EvalReport& r = p.report;
    h << "<tr><td class=\"text\">" << HtmlEscape(p.name) << "</td><td>" << r.truth_frames << "</td><td>"
      << r.detection_frames << "</td><td>" << r.missing_detection_frames << "</td><td>" << r.detections
      << "</td><td>" << r.detections_on_targets << "</td><td>" << r.detections_on_clutter << "</td><td>"
      << r.phantoms.total << "</td><td>" << Fixed(r.phantoms.mean_per_frame, 2) << "</td><td>"
      << r.phantoms.max_per_frame << "</td><td>"
      << (r.mean_latency_ms ? Fixed(*r.mean_latency_ms, 2) : "-") << "</td><td>"
      << (r.max_latency_ms ? Fixed(*r.max_latency_ms, 2) : "-") << "</td></tr>\n";
  }
  h << "</table>\n";

  h << "<h2>Plots</h2>\n";
  if (!plot_note.empty()) h << "<p>" << HtmlEscape(plot_note) << "</p>\n";
  std::string current_target;
  bool first = true;
  for (const PlotFile& plot : plots) {
    if (first || plot.target_id != current_target) {
      current_target = plot.target_id;
      first = false;
      std::string label;
      if (const TargetResult* t = FindTarget(pipelines.front().report, plot.target_id)) label = t->label;
      h << "<h3>" << HtmlEscape(plot.target_id) << (label.empty() ? "" : " (" + HtmlEscape(label) + ")")
        << "</h3>\n";
    }
    h << "<figure><img src=\"" << HtmlEscape(plot.file) << "\" alt=\"" << HtmlEscape(plot.title)
      << "\"><figcaption>" << HtmlEscape(plot.title) << "</figcaption></figure>\n";
  }
  h << "</body>\n</html>\n";
  return h.str();
}

void WriteReportHtml(const std::filesystem::path& path, const std::vector<PipelineReport>& pipelines,
                     const std::string& truth_source, const std::vector<PlotFile>& plots,
                     const std::string& plot_note) {
  WriteFileAtomically(path, ReportHtml(pipelines, truth_source, plots, plot_note));
}

}  // namespace raven::eval
