#include "raven/cluster/subpixel_edges.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <stdexcept>

namespace raven {
namespace {

constexpr int kMaxExtreme = 8;

// The four edges, each with its outward direction.
enum class Edge { kTop, kBottom, kLeft, kRight };

struct EdgeShift {
  bool valid = false;
  double shift_px = 0;  // outward
};

// How much of colour p lies along the line from background b to object o
// (eq. 3-1's colour space, d = o - b, d2 = |d|^2), in units of d2, clamped
// to [0, d2]: the pixel's coverage by the object times d2.
inline int Coverage(const uint8_t* p, const uint8_t* b, const int (&d)[3], int d2) {
  const int dot = (p[0] - b[0]) * d[0] + (p[1] - b[1]) * d[1] + (p[2] - b[2]) * d[2];
  return std::clamp(dot, 0, d2);
}

EdgeShift RefineEdge(const cv::Mat& image, const cv::Rect& w, Edge edge,
                     const SubpixelEdgeOptions& options) {
  const bool horizontal = edge == Edge::kTop || edge == Edge::kBottom;
  // The box's side along the edge, and across it (the object colour one
  // pixel inside must lie inside the box, off its far edge).
  const int along = horizontal ? w.width : w.height;
  const int across = horizontal ? w.height : w.width;
  if (across < options.min_side_px) return {};
  // The edge pixel at k = 0, and the byte steps along the edge and outward
  // (t = -1 one inside: object; 0 the edge pixel; 1 just outside; 2 the
  // background).
  const int row = static_cast<int>(image.step[0]);
  cv::Point first;
  int step_along = 3, step_out = -row;
  switch (edge) {
    case Edge::kTop: first = {w.x, w.y}; break;
    case Edge::kBottom: first = {w.x, w.y + w.height - 1}; step_out = row; break;
    case Edge::kLeft: first = {w.x, w.y}; step_along = row; step_out = -3; break;
    case Edge::kRight: first = {w.x + w.width - 1, w.y}; step_along = row; step_out = 3; break;
  }
  const int room = edge == Edge::kTop      ? first.y
                   : edge == Edge::kBottom ? image.rows - 1 - first.y
                   : edge == Edge::kLeft   ? first.x
                                           : image.cols - 1 - first.x;
  if (room < 2) return {};
  const int extreme = std::clamp(options.extreme, 1, kMaxExtreme);
  std::array<double, kMaxExtreme> best{};  // descending
  int kept = 0, columns = 0;
  const double min_d2 = options.min_contrast * options.min_contrast;
  const uint8_t* edge_px = image.ptr<uint8_t>(first.y) + 3 * first.x;
  for (int k = 0; k < along; ++k, edge_px += step_along) {
    const uint8_t* o = edge_px - step_out;
    const uint8_t* b = edge_px + 2 * step_out;
    const int d[3] = {o[0] - b[0], o[1] - b[1], o[2] - b[2]};
    const int d2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    if (d2 < min_d2 || d2 == 0) continue;
    // a_out - (1 - a_in), the coverages a = Coverage / d2.
    const double shift =
        static_cast<double>(Coverage(edge_px + step_out, b, d, d2) + Coverage(edge_px, b, d, d2) - d2) / d2;
    ++columns;
    // Insert into the descending list of the largest shifts.
    int i = std::min(kept, extreme - 1);
    if (kept < extreme) ++kept;
    else if (shift <= best[extreme - 1]) continue;
    while (i > 0 && best[i - 1] < shift) {
      best[i] = best[i - 1];
      --i;
    }
    best[i] = shift;
  }
  if (columns < std::max(1, options.min_columns) || kept == 0) return {};
  double sum = 0;
  for (int i = 0; i < kept; ++i) sum += best[i];
  return {true, std::clamp(sum / kept, -options.max_shift_px, options.max_shift_px)};
}

}  // namespace

std::string SubpixelEdgeOptions::Check() const {
  if (!(min_contrast >= 0)) return "min_contrast: must be >= 0";
  if (min_columns < 1) return "min_columns: must be >= 1";
  if (extreme < 1 || extreme > kMaxExtreme) return "extreme: must be in [1, 8]";
  if (!(max_shift_px >= 0 && max_shift_px <= 2)) return "max_shift_px: must be in [0, 2]";
  if (min_side_px < 3) return "min_side_px: must be >= 3";
  return {};
}

SubpixelEdges RefineWindowEdges(const cv::Mat& image, const cv::Rect& window,
                                const SubpixelEdgeOptions& options) {
  if (image.type() != CV_8UC3) throw std::invalid_argument("RefineWindowEdges: image must be CV_8UC3");
  if (window.width <= 0 || window.height <= 0 || (window & cv::Rect(0, 0, image.cols, image.rows)) != window)
    throw std::invalid_argument("RefineWindowEdges: window must be non-empty and inside the image");
  SubpixelEdges out;
  out.box = cv::Rect2d(window.x, window.y, window.width, window.height);
  if (!options.enabled) return out;
  const EdgeShift top = RefineEdge(image, window, Edge::kTop, options);
  const EdgeShift bottom = RefineEdge(image, window, Edge::kBottom, options);
  const EdgeShift left = RefineEdge(image, window, Edge::kLeft, options);
  const EdgeShift right = RefineEdge(image, window, Edge::kRight, options);
  double x0 = window.x, y0 = window.y, x1 = window.x + window.width, y1 = window.y + window.height;
  if (top.valid) y0 -= top.shift_px;
  if (bottom.valid) y1 += bottom.shift_px;
  if (left.valid) x0 -= left.shift_px;
  if (right.valid) x1 += right.shift_px;
  // Two edges moving inward by up to a pixel each can meet on a thin box:
  // keep at least a pixel.
  if (x1 - x0 < 1 || y1 - y0 < 1) return out;
  out.box = cv::Rect2d(x0, y0, x1 - x0, y1 - y0);
  out.edges_moved = top.valid + bottom.valid + left.valid + right.valid;
  return out;
}

}  // namespace raven
