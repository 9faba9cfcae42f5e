#include "raven/recognition/library_file.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "raven/io/atomic_file.h"

namespace raven::recognition {
namespace {

using nlohmann::json;

constexpr const char* kScaleNames[kNumScales] = {"16", "8", "4", "2"};

// A float as the shortest decimal of at most 9 significant digits that
// reads back as the same float.
json Number(float v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.9g", static_cast<double>(v));
  return std::strtod(buffer, nullptr);
}

json Numbers(const std::vector<float>& values) {
  json a = json::array();
  for (float v : values) a.push_back(Number(v));
  return a;
}

// Field access that names what is wrong.
[[noreturn]] void Fail(const std::string& field, const std::string& problem) {
  throw std::invalid_argument(field + ": " + problem);
}

const json& Member(const json& object, const std::string& key, const std::string& where) {
  if (!object.is_object()) Fail(where, "expected an object");
  const auto it = object.find(key);
  if (it == object.end()) Fail(where.empty() ? key : where + "." + key, "missing");
  return *it;
}

std::string Join(const std::string& where, const std::string& key) {
  return where.empty() ? key : where + "." + key;
}

std::string String(const json& object, const std::string& key, const std::string& where) {
  const json& v = Member(object, key, where);
  if (!v.is_string()) Fail(Join(where, key), "expected a string");
  return v.get<std::string>();
}

double Double(const json& object, const std::string& key, const std::string& where) {
  const json& v = Member(object, key, where);
  if (!v.is_number()) Fail(Join(where, key), "expected a number");
  const double d = v.get<double>();
  if (!std::isfinite(d)) Fail(Join(where, key), "not finite");
  return d;
}

int Int(const json& object, const std::string& key, const std::string& where) {
  const json& v = Member(object, key, where);
  if (!v.is_number_integer()) Fail(Join(where, key), "expected an integer");
  return v.get<int>();
}

std::vector<float> FloatArray(const json& object, const std::string& key, const std::string& where,
                              size_t expected, const std::string& what) {
  const json& v = Member(object, key, where);
  const std::string field = Join(where, key);
  if (!v.is_array()) Fail(field, "expected an array");
  if (v.size() != expected)
    Fail(field, "expected " + std::to_string(expected) + " numbers" + what + ", got " +
                    std::to_string(v.size()));
  std::vector<float> out;
  out.reserve(v.size());
  for (size_t i = 0; i < v.size(); ++i) {
    if (!v[i].is_number()) Fail(field + "[" + std::to_string(i) + "]", "expected a number");
    const double d = v[i].get<double>();
    if (!(d >= 0.0 && d <= 1.0))
      Fail(field + "[" + std::to_string(i) + "]", "must be in [0, 1], got " + v[i].dump());
    out.push_back(static_cast<float>(d));
  }
  return out;
}

void PositiveFinite(double v, const std::string& field) {
  if (!(v > 0.0) || !std::isfinite(v)) Fail(field, "must be finite and > 0, got " + std::to_string(v));
}

}  // namespace

json LibraryToJson(const ObjectLibrary& lib) {
  if (const std::string e = lib.Check(); !e.empty())
    throw std::invalid_argument("object library: " + e);
  json j;
  j["format"] = kLibraryFormat;
  j["version"] = kLibraryVersion;
  j["signature"] = {{"planes", SignaturePlanesName(lib.signature.planes)},
                    {"chromaticity", lib.signature.chromaticity},
                    {"size_px", kSignatureSizePx},
                    {"min_tile_px", kMinTilePx}};
  j["chromaticity_weight"] = lib.chromaticity_weight;
  j["default_mode"] = ThresholdModeName(lib.default_mode);
  j["size_tolerance"] = lib.size_tolerance;
  json labels = json::array();
  for (size_t i = 0; i < lib.labels.size(); ++i) {
    const LabelThresholds& t = lib.thresholds[i];
    const LabelTraining& tr = lib.training[i];
    json single = json::array(), scale = json::array();
    for (int b = 0; b < kNumSizeBands; ++b) {
      single.push_back(t.single[b]);
      scale.push_back(t.per_scale[b]);
    }
    labels.push_back({{"name", lib.labels[i]},
                      {"thresholds", single},
                      {"scale_thresholds", scale},
                      {"training",
                       {{"views", tr.views},
                        {"single_misses", tr.single_misses},
                        {"single_false_alarms", tr.single_false_alarms},
                        {"per_scale_misses", tr.per_scale_misses},
                        {"per_scale_false_alarms", tr.per_scale_false_alarms}}}});
  }
  j["labels"] = std::move(labels);
  json views = json::array();
  for (const LibraryView& v : lib.views) {
    views.push_back({{"label", lib.labels[v.label]},
                     {"source", v.source},
                     {"aspect", AspectClassName(v.signature.aspect)},
                     {"size_px", v.size_px},
                     {"values", Numbers(v.signature.values)},
                     {"coverage", Numbers(v.signature.coverage)}});
  }
  j["views"] = std::move(views);
  return j;
}

ObjectLibrary LibraryFromJson(const json& j) {
  if (!j.is_object()) Fail("(top level)", "expected an object");
  const std::string format = String(j, "format", "");
  if (format != kLibraryFormat) Fail("format", "expected '" + std::string(kLibraryFormat) + "', got '" + format + "'");
  const int version = Int(j, "version", "");
  if (version != kLibraryVersion)
    Fail("version", "this raven reads version " + std::to_string(kLibraryVersion) + ", the file is version " +
                        std::to_string(version));
  ObjectLibrary lib;
  const json& sig = Member(j, "signature", "");
  const std::string planes = String(sig, "planes", "signature");
  const auto parsed_planes = ParseSignaturePlanes(planes);
  if (!parsed_planes) Fail("signature.planes", "expected 'bgr' or 'gray', got '" + planes + "'");
  lib.signature.planes = *parsed_planes;
  {
    const json& chroma = Member(sig, "chromaticity", "signature");
    if (!chroma.is_boolean()) Fail("signature.chromaticity", "expected true or false");
    lib.signature.chromaticity = chroma.get<bool>();
  }
  lib.chromaticity_weight = Double(j, "chromaticity_weight", "");
  lib.size_tolerance = Double(j, "size_tolerance", "");
  if (!(lib.size_tolerance >= 1.0 && lib.size_tolerance <= 100.0)) Fail("size_tolerance", "must be in [1, 100]");
  if (!(lib.chromaticity_weight >= 0.0 && lib.chromaticity_weight <= 100.0))
    Fail("chromaticity_weight", "must be in [0, 100]");
  if (Int(sig, "size_px", "signature") != kSignatureSizePx)
    Fail("signature.size_px", "this raven computes " + std::to_string(kSignatureSizePx) + " px signatures");
  if (Int(sig, "min_tile_px", "signature") != kMinTilePx)
    Fail("signature.min_tile_px", "this raven computes down to " + std::to_string(kMinTilePx) + " px tiles");
  const std::string mode = String(j, "default_mode", "");
  const auto parsed_mode = ParseThresholdMode(mode);
  if (!parsed_mode) Fail("default_mode", "expected 'single' or 'per-scale', got '" + mode + "'");
  lib.default_mode = *parsed_mode;

  const json& labels = Member(j, "labels", "");
  if (!labels.is_array() || labels.empty()) Fail("labels", "expected a non-empty array");
  for (size_t i = 0; i < labels.size(); ++i) {
    const std::string where = "labels[" + std::to_string(i) + "]";
    const json& l = labels[i];
    const std::string name = String(l, "name", where);
    if (name.empty()) Fail(where + ".name", "empty");
    if (!lib.labels.empty() && !(lib.labels.back() < name))
      Fail(where + ".name", "'" + name + "' not sorted or repeated");
    lib.labels.push_back(name);
    LabelThresholds t;
    const json& single = Member(l, "thresholds", where);
    if (!single.is_array() || single.size() != kNumSizeBands)
      Fail(where + ".thresholds", "expected " + std::to_string(kNumSizeBands) + " numbers (one per size band)");
    const json& scale = Member(l, "scale_thresholds", where);
    if (!scale.is_array() || scale.size() != kNumSizeBands)
      Fail(where + ".scale_thresholds", "expected " + std::to_string(kNumSizeBands) + " arrays (one per size band)");
    for (int b = 0; b < kNumSizeBands; ++b) {
      const std::string field = where + ".thresholds[" + std::to_string(b) + "]";
      if (!single[b].is_number()) Fail(field, "expected a number");
      t.single[b] = single[b].get<double>();
      PositiveFinite(t.single[b], field + " (" + SizeBandName(b) + ")");
      const std::string sfield = where + ".scale_thresholds[" + std::to_string(b) + "]";
      if (!scale[b].is_array() || scale[b].size() != kNumScales)
        Fail(sfield, "expected " + std::to_string(kNumScales) + " numbers (16, 8, 4, 2 px)");
      for (int sc = 0; sc < kNumScales; ++sc) {
        const std::string f = sfield + "[" + std::to_string(sc) + "]";
        if (!scale[b][sc].is_number()) Fail(f, "expected a number");
        t.per_scale[b][sc] = scale[b][sc].get<double>();
        PositiveFinite(t.per_scale[b][sc], f + " (" + kScaleNames[sc] + " px)");
      }
    }
    lib.thresholds.push_back(t);
    LabelTraining tr;
    const json& train = Member(l, "training", where);
    const std::string tw = where + ".training";
    tr.views = Int(train, "views", tw);
    tr.single_misses = Int(train, "single_misses", tw);
    tr.single_false_alarms = Int(train, "single_false_alarms", tw);
    tr.per_scale_misses = Int(train, "per_scale_misses", tw);
    tr.per_scale_false_alarms = Int(train, "per_scale_false_alarms", tw);
    lib.training.push_back(tr);
  }

  const json& views = Member(j, "views", "");
  if (!views.is_array() || views.empty()) Fail("views", "expected a non-empty array");
  const int planes_per_tile = ValuesPerTile(lib.signature.planes, lib.signature.chromaticity);
  for (size_t i = 0; i < views.size(); ++i) {
    const std::string where = "views[" + std::to_string(i) + "]";
    const json& v = views[i];
    LibraryView view;
    const std::string label = String(v, "label", where);
    view.label = lib.LabelIndex(label);
    if (view.label < 0) Fail(where + ".label", "'" + label + "' is not one of the labels");
    view.source = String(v, "source", where);
    const std::string aspect = String(v, "aspect", where);
    const auto parsed_aspect = ParseAspectClass(aspect);
    if (!parsed_aspect) Fail(where + ".aspect", "expected 1/4, 1/2, 1, 2 or 4, got '" + aspect + "'");
    view.signature.aspect = *parsed_aspect;
    view.size_px = Int(v, "size_px", where);
    if (view.size_px < 1 || view.size_px > kMaxEffectiveSizePx)
      Fail(where + ".size_px", "must be in [1, " + std::to_string(kMaxEffectiveSizePx) + "]");
    const SignatureLayout& layout = LayoutFor(*parsed_aspect);
    const std::string for_aspect = " for aspect " + aspect + " (" + std::to_string(layout.total_tiles) +
                                   " sub-images x " + std::to_string(planes_per_tile) + " values)";
    view.signature.values = FloatArray(v, "values", where,
                                       static_cast<size_t>(layout.total_tiles) * planes_per_tile, for_aspect);
    view.signature.coverage = FloatArray(v, "coverage", where, static_cast<size_t>(layout.total_tiles),
                                         " (one per sub-image)");
    lib.views.push_back(std::move(view));
  }
  if (const std::string e = lib.Check(); !e.empty()) Fail("library", e);
  return lib;
}

void WriteLibraryFile(const std::filesystem::path& path, const ObjectLibrary& library) {
  const json j = LibraryToJson(library);
  WriteFileAtomically(path, j.dump() + "\n");
}

ObjectLibrary ReadLibraryFile(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path.string() + ": cannot read");
  std::stringstream buffer;
  buffer << in.rdbuf();
  if (in.bad()) throw std::runtime_error(path.string() + ": read error");
  json j;
  try {
    j = json::parse(buffer.str());
  } catch (const json::parse_error& e) {
    throw std::runtime_error(path.string() + ": not a raven object library (invalid JSON: " + e.what() + ")");
  }
  try {
    return LibraryFromJson(j);
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(path.string() + ": " + e.what());
  }
}

}  // namespace raven::recognition
