// What `raven eval` writes: metrics.json, the compact table printed on
// stdout, and report.html. Plots are in plots.h. Each takes one or two
// PipelineReport (two pipelines are shown side by side) evaluated against the
// same truth with the same options.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "raven/eval/evaluate.h"
#include "raven/eval/plots.h"

namespace raven::eval {

// metrics.json: {"tool", "truth", "options" (the tolerances used),
// "summary" (the table's rows), "pipelines": [{"name", "detections",
// "frames", "detections_count", "phantoms", "latency_ms", "overall",
// "labels", "targets": [{"id", "label", "frames_present", ...,"errors",
// "series": [{"frame", "range_m", "normalized_distance", "selected",
// "detected", "detections_on", "confidence", "ex", "ey", "ez", "er", "ew",
// "eh"}]}]}]}. Errors are fractions (0.05 = 5 %); undefined values are null.
// Throws std::invalid_argument when pipelines is empty.
nlohmann::json MetricsJson(const std::vector<PipelineReport>& pipelines,
                           const std::string& truth_source);

// Writes MetricsJson (indented) to path atomically.
void WriteMetricsJson(const std::filesystem::path& path,
                      const std::vector<PipelineReport>& pipelines, const std::string& truth_source);

// The compact table: one row per target (id, label, frames present, then per
// pipeline: mean confidence, mean |ex| |ey| |ez| |er| |ew| |eh| in per cent,
// phantoms per frame on the overall row) and an overall row; two pipelines
// get a column group each, headed by the pipeline name. Ends with a line of
// the tolerances used. "-" where a value is undefined.
std::string FormatTable(const std::vector<PipelineReport>& pipelines);

// report.html: a self-contained page (inline style, no scripts) with the
// tolerances, the summary table, the per-label table, and the plots as <img>
// tags with paths relative to the page. plot_note, when not empty, is shown
// above the plots (e.g. why there are none).
std::string ReportHtml(const std::vector<PipelineReport>& pipelines, const std::string& truth_source,
                       const std::vector<PlotFile>& plots, const std::string& plot_note);

// Writes ReportHtml to path atomically.
void WriteReportHtml(const std::filesystem::path& path, const std::vector<PipelineReport>& pipelines,
                     const std::string& truth_source, const std::vector<PlotFile>& plots,
                     const std::string& plot_note);

}  // namespace raven::eval
