// The object-library file (`raven library build --out LIB`, read by
// `raven recognize --library LIB` and `raven run --library LIB`).
//
// A JSON document, format "raven-object-library", version 1:
//   {"format": "raven-object-library", "version": 1,
//    "signature": {"planes": "bgr"|"gray", "chromaticity": true|false, "size_px": 16,
//                  "min_tile_px": 2},
//    "chromaticity_weight": w, "size_tolerance": t,
//    "default_mode": "single"|"per-scale",
//    "labels": [{"name": "stop", "thresholds": [T per size band],
//                "scale_thresholds": [[T16, T8, T4, T2] per size band],
//                "training": {"views": n, "single_misses": m, "single_false_alarms": f,
//                             "per_scale_misses": m, "per_scale_false_alarms": f}}, ...],
//    "views": [{"label": "stop", "source": "stop/view-000.png", "aspect": "1",
//               "size_px": s, "values": [F...], "coverage": [c...]}, ...]}
// Thresholds are level distances (object_library.h), per size band (2-3,
// 4-7, 8-15, 16-32 px) and, for scale_thresholds, per sub-image size 16,
// 8, 4, 2 px. Signature values are floats
// written with (at most) 9 significant digits and thresholds are doubles
// written in full, so a library reads back bit for bit.
//
// Why JSON: the file is small (a few hundred views of at most 340 numbers),
// diffable and inspectable with standard tools, and each field can be
// validated and named in an error. The version is checked first: a reader
// refuses versions it does not know instead of guessing.
#pragma once

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "raven/recognition/object_library.h"

namespace raven::recognition {

inline constexpr const char* kLibraryFormat = "raven-object-library";
inline constexpr int kLibraryVersion = 1;

nlohmann::json LibraryToJson(const ObjectLibrary& library);
// Throws std::invalid_argument naming the field ("views[3].values: expected
// 255 numbers for aspect 1, got 254"); the result passes library.Check().
ObjectLibrary LibraryFromJson(const nlohmann::json& j);

// Writes atomically (temporary file + rename, io/atomic_file.h). Throws
// std::invalid_argument when library.Check() fails, std::runtime_error
// naming the path when it cannot be written.
void WriteLibraryFile(const std::filesystem::path& path, const ObjectLibrary& library);

// Throws std::runtime_error "PATH: FIELD: problem" (or "PATH: not a raven
// object library: ..." / "PATH: cannot read") on any error.
ObjectLibrary ReadLibraryFile(const std::filesystem::path& path);

}  // namespace raven::recognition
