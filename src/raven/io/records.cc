#include "raven/io/records.h"

#include <cmath>
#include <fstream>
#include <ostream>
#include <stdexcept>

#include <nlohmann/json.hpp>

namespace raven {
namespace {

using nlohmann::json;

[[noreturn]] void Fail(const std::string& field, const std::string& what) {
  throw std::invalid_argument(field + ": " + what);
}

const json& Require(const json& j, const char* key, const std::string& where) {
  if (!j.is_object()) Fail(where.empty() ? "record" : where, "expected an object");
  auto it = j.find(key);
  if (it == j.end()) Fail(where.empty() ? key : where + "." + key, "missing");
  return *it;
}

double Number(const json& j, const std::string& field) {
  if (!j.is_number()) Fail(field, "expected a number");
  const double v = j.get<double>();
  if (!std::isfinite(v)) Fail(field, "not finite");
  return v;
}

template <size_t N>
std::array<double, N> Numbers(const json& j, const std::string& field) {
  if (!j.is_array() || j.size() != N) Fail(field, "expected " + std::to_string(N) + " numbers");
  std::array<double, N> out{};
  for (size_t i = 0; i < N; ++i) out[i] = Number(j[i], field + "[" + std::to_string(i) + "]");
  return out;
}

BoxPx Box(const json& j, const std::string& field) {
  const auto v = Numbers<4>(j, field);
  if (v[2] < 0 || v[3] < 0) Fail(field, "negative width or height");
  return BoxPx{v[0], v[1], v[2], v[3]};
}

int64_t FrameIndex(const json& j) {
  const json& f = Require(j, "frame", "");
  if (!f.is_number_integer()) Fail("frame", "expected an integer");
  const int64_t v = f.get<int64_t>();
  if (v < 0) Fail("frame", "negative");
  return v;
}

const json& ObjectsArray(const json& j) {
  const json& objects = Require(j, "objects", "");
  if (!objects.is_array()) Fail("objects", "expected an array");
  return objects;
}

json BoxJson(const BoxPx& b) { return json::array({b.x, b.y, b.w, b.h}); }

template <typename Frame, typename Parse>
std::vector<Frame> ReadJsonLines(const std::string& path, const JsonLinesOptions& options,
                                 Parse parse) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot open file");
  std::vector<Frame> frames;
  std::string line;
  size_t line_number = 0;
  while (true) {
    line.clear();
    // Read by hand so that an enormous line is refused before it is held.
    char c;
    bool got_any = false;
    bool ended_with_newline = false;
    while (in.get(c)) {
      got_any = true;
      if (c == '\n') {
        ended_with_newline = true;
        break;
      }
      line.push_back(c);
      if (line.size() > options.max_line_bytes) {
        throw std::runtime_error(path + ":" + std::to_string(line_number + 1) +
                                 ": line longer than " + std::to_string(options.max_line_bytes) +
                                 " bytes");
      }
    }
    if (!got_any) break;
    ++line_number;
    (void)ended_with_newline;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find_first_not_of(" \t") == std::string::npos) continue;
    const std::string where = path + ":" + std::to_string(line_number) + ": ";
    // The JSON lexer stops at a NUL byte as at the end of the input, so
    // "{...}\0junk" would pass as "{...}": a line with one is corrupt.
    if (const size_t nul = line.find('\0'); nul != std::string::npos)
      throw std::runtime_error(where + "NUL byte at column " + std::to_string(nul + 1) +
                               " (binary data in a JSON-lines file)");
    json j;
    try {
      j = json::parse(line);
    } catch (const json::exception& e) {
      throw std::runtime_error(where + "malformed JSON (" + std::string(e.what()) + ")");
    }
    try {
      Frame frame = parse(j);
      if (!frames.empty() && frame.frame <= frames.back().frame) {
        throw std::invalid_argument("frame: " + std::to_string(frame.frame) +
                                    " does not follow frame " +
                                    std::to_string(frames.back().frame));
      }
      frames.push_back(std::move(frame));
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(where + e.what());
    } catch (const json::exception& e) {
      throw std::runtime_error(where + e.what());
    }
  }
  if (in.bad()) throw std::runtime_error(path + ": read error");
  return frames;
}

}  // namespace

nlohmann::json ToJson(const TruthFrame& frame) {
  json objects = json::array();
  for (const TruthObject& o : frame.objects) {
    objects.push_back({{"id", o.id},
                       {"label", o.label},
                       {"bbox", BoxJson(o.bbox)},
                       {"position_m", o.position_m},
                       {"size_m", o.size_m},
                       {"disparity_px", o.disparity_px}});
  }
  return json{{"frame", frame.frame}, {"objects", std::move(objects)}};
}

nlohmann::json ToJson(const DetectionFrame& frame) {
  json objects = json::array();
  for (const Detection& d : frame.objects) {
    objects.push_back({{"bbox", BoxJson(d.bbox)},
                       {"disparity_px", d.disparity_px},
                       {"position_m", d.position_m},
                       {"size_m", d.size_m},
                       {"label", d.label ? json(*d.label) : json(nullptr)},
                       {"label_score", d.label_score},
                       {"score", d.score}});
  }
  return json{{"frame", frame.frame}, {"latency_ms", frame.latency_ms},
              {"objects", std::move(objects)}};
}

TruthFrame TruthFrameFromJson(const nlohmann::json& j) {
  TruthFrame frame;
  frame.frame = FrameIndex(j);
  const json& objects = ObjectsArray(j);
  frame.objects.reserve(objects.size());
  for (size_t i = 0; i < objects.size(); ++i) {
    const std::string at = "objects[" + std::to_string(i) + "]";
    const json& o = objects[i];
    TruthObject t;
    const json& id = Require(o, "id", at);
    if (!id.is_string() || id.get<std::string>().empty()) Fail(at + ".id", "expected a non-empty string");
    t.id = id.get<std::string>();
    const json& label = Require(o, "label", at);
    if (!label.is_string()) Fail(at + ".label", "expected a string");
    t.label = label.get<std::string>();
    t.bbox = Box(Require(o, "bbox", at), at + ".bbox");
    t.position_m = Numbers<3>(Require(o, "position_m", at), at + ".position_m");
    t.size_m = Numbers<2>(Require(o, "size_m", at), at + ".size_m");
    if (t.size_m[0] < 0 || t.size_m[1] < 0) Fail(at + ".size_m", "negative size");
    t.disparity_px = Number(Require(o, "disparity_px", at), at + ".disparity_px");
    frame.objects.push_back(std::move(t));
  }
  return frame;
}

DetectionFrame DetectionFrameFromJson(const nlohmann::json& j) {
  DetectionFrame frame;
  frame.frame = FrameIndex(j);
  if (auto it = j.find("latency_ms"); it != j.end()) frame.latency_ms = Number(*it, "latency_ms");
  const json& objects = ObjectsArray(j);
  frame.objects.reserve(objects.size());
  for (size_t i = 0; i < objects.size(); ++i) {
    const std::string at = "objects[" + std::to_string(i) + "]";
    const json& o = objects[i];
    Detection d;
    d.bbox = Box(Require(o, "bbox", at), at + ".bbox");
    d.disparity_px = Number(Require(o, "disparity_px", at), at + ".disparity_px");
    d.position_m = Numbers<3>(Require(o, "position_m", at), at + ".position_m");
    d.size_m = Numbers<2>(Require(o, "size_m", at), at + ".size_m");
    if (auto it = o.find("label"); it != o.end() && !it->is_null()) {
      if (!it->is_string()) Fail(at + ".label", "expected a string or null");
      d.label = it->get<std::string>();
    }
    if (auto it = o.find("label_score"); it != o.end()) d.label_score = Number(*it, at + ".label_score");
    if (auto it = o.find("score"); it != o.end()) d.score = Number(*it, at + ".score");
    frame.objects.push_back(std::move(d));
  }
  return frame;
}

std::vector<TruthFrame> ReadTruthFile(const std::string& path, const JsonLinesOptions& options) {
  return ReadJsonLines<TruthFrame>(path, options, TruthFrameFromJson);
}

std::vector<DetectionFrame> ReadDetectionsFile(const std::string& path,
                                               const JsonLinesOptions& options) {
  return ReadJsonLines<DetectionFrame>(path, options, DetectionFrameFromJson);
}

void WriteJsonLine(std::ostream& out, const nlohmann::json& record) {
  out << record.dump() << '\n';
  out.flush();
}

}  // namespace raven
