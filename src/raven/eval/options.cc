#include "raven/eval/options.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace raven::eval {
namespace {

std::string Describe(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

bool Contains(const std::vector<std::string>& labels, const std::string& label) {
  return std::find(labels.begin(), labels.end(), label) != labels.end();
}

}  // namespace

const char* CorrespondenceName(Correspondence c) {
  switch (c) {
    case Correspondence::kDisparity: return "disparity";
    case Correspondence::kRange: return "range";
  }
  return "unknown";
}

Correspondence ParseCorrespondence(const std::string& name) {
  if (name == "disparity") return Correspondence::kDisparity;
  if (name == "range") return Correspondence::kRange;
  throw std::invalid_argument("correspondence: expected 'disparity' or 'range', got '" + name + "'");
}

bool EvalOptions::IsTarget(const std::string& label) const {
  if (!target_labels.empty()) return Contains(target_labels, label);
  return !Contains(clutter_labels, label);
}

std::string EvalOptions::Check() const {
  for (const std::string& label : target_labels)
    if (label.empty()) return "target_labels: empty label";
  for (const std::string& label : clutter_labels)
    if (label.empty()) return "clutter_labels: empty label";
  // 10000 frames either side is far beyond any drive; the bound keeps the
  // window arithmetic in int64 range and catches a misplaced argument.
  if (window_half_width < 0 || window_half_width > 10000)
    return "window_half_width: must be in [0, 10000], got " + std::to_string(window_half_width);
  if (!std::isfinite(disparity_tolerance_px) || disparity_tolerance_px < 0)
    return "disparity_tolerance_px: must be a finite number >= 0, got " +
           Describe(disparity_tolerance_px);
  if (!std::isfinite(containment) || !(containment > 0) || containment > 1)
    return "containment: must be in (0, 1], got " + Describe(containment);
  if (!std::isfinite(box_margin_px) || box_margin_px < 0)
    return "box_margin_px: must be a finite number >= 0, got " + Describe(box_margin_px);
  if (correspondence != Correspondence::kDisparity && correspondence != Correspondence::kRange)
    return "correspondence: unknown value";
  return {};
}

}  // namespace raven::eval
