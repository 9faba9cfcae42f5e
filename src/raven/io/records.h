// The JSON-lines records of CONTRACT.md: ground truth (truth.jsonl) and
// detections (raven run --out). One JSON object per line, one line per frame.
#pragma once

#include <array>
#include <cstdint>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

namespace raven {

// A bounding box in right-image pixels: (x, y) top-left corner, column then
// row, zero-based; w, h in pixels (CONTRACT "Coordinate frame and units").
struct BoxPx {
  double x = 0, y = 0, w = 0, h = 0;
  double Area() const { return w > 0 && h > 0 ? w * h : 0.0; }
};

// One object of a truth.jsonl line.
struct TruthObject {
  std::string id;                              // unique across the sequence, e.g. "stop-1"
  std::string label;                           // library label or vehicle/pole/building/tree/...
  BoxPx bbox;                                  // visible bounding box in the right image
  std::array<double, 3> position_m{};          // centre of the visible rectangle at the object's range
  std::array<double, 2> size_m{};              // width, height of that rectangle, metres
  double disparity_px = 0;                     // true disparity of position_m
};

struct TruthFrame {
  int64_t frame = 0;
  std::vector<TruthObject> objects;
};

// One object of a detections line.
struct Detection {
  BoxPx bbox;
  double disparity_px = 0;
  std::array<double, 3> position_m{};
  std::array<double, 2> size_m{};
  std::optional<std::string> label;  // null when not recognised
  double label_score = 0;
  double score = 0;
};

struct DetectionFrame {
  int64_t frame = 0;
  double latency_ms = 0;
  std::vector<Detection> objects;
};

// JSON conversion. The readers throw std::invalid_argument naming the field
// at fault ("objects[2].bbox: expected 4 numbers").
nlohmann::json ToJson(const TruthFrame& frame);
nlohmann::json ToJson(const DetectionFrame& frame);
TruthFrame TruthFrameFromJson(const nlohmann::json& j);
DetectionFrame DetectionFrameFromJson(const nlohmann::json& j);

// Reads a whole JSON-lines file. Throws std::runtime_error with one line
// naming the file, line number and field ("truth.jsonl:7: objects[0].bbox:
// expected 4 numbers"). Blank lines are skipped; frames must be strictly
// increasing; a line longer than max_line_bytes is refused before parsing.
struct JsonLinesOptions {
  size_t max_line_bytes = 64u << 20;  // 64 MiB: a frame of a few thousand objects fits easily
};
std::vector<TruthFrame> ReadTruthFile(const std::string& path, const JsonLinesOptions& options = {});
std::vector<DetectionFrame> ReadDetectionsFile(const std::string& path,
                                               const JsonLinesOptions& options = {});

// Writes one record as one line and flushes it (a run killed mid-way loses at
// most the frame in flight).
void WriteJsonLine(std::ostream& out, const nlohmann::json& record);

}  // namespace raven
