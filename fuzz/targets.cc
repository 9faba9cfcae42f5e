#include "targets.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "raven/core/rig.h"
#include "raven/io/records.h"
#include "raven/io/rig_file.h"
#include "raven/pipeline/raven_pipeline.h"
#include "raven/source/image_file.h"

namespace raven::fuzz {
namespace {

namespace fs = std::filesystem;

// The scratch files of this process, removed when it exits (libFuzzer ends
// a bounded run with exit(), the replay test returns from main()).
struct ScratchFiles {
  std::vector<std::string> paths;
  ~ScratchFiles() {
    std::error_code ignored;
    for (const std::string& p : paths) fs::remove(p, ignored);
  }
};

// One scratch file per process and name: libFuzzer runs inputs one after
// another in a process, and parallel jobs are separate processes. In RAM
// (/dev/shm) where there is one: fuzzing writes it millions of times.
std::string ScratchPath(const std::string& name) {
  static const fs::path dir = [] {
    std::error_code ec;
    fs::path shm = "/dev/shm";
    if (fs::is_directory(shm, ec)) return shm;
    return fs::temp_directory_path();
  }();
  static ScratchFiles files;
  std::string path = (dir / ("raven-fuzz-" + std::to_string(::getpid()) + "-" + name)).string();
  if (std::find(files.paths.begin(), files.paths.end(), path) == files.paths.end())
    files.paths.push_back(path);
  return path;
}

void WriteBytes(const std::string& path, const uint8_t* data, size_t size) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  out.close();
  if (!out) throw std::logic_error(path + ": cannot write the scratch file");
}

bool Finite(double v) { return std::isfinite(v); }

std::string SameRig(const Rig& a, const Rig& b) {
  if (a.image_width != b.image_width || a.image_height != b.image_height) return "image size";
  auto close = [](double x, double y) { return x == y || std::abs(x - y) <= 1e-12 * std::abs(x); };
  if (!close(a.baseline_m, b.baseline_m)) return "baseline_m";
  if (!close(a.hfov_deg, b.hfov_deg)) return "hfov_deg";
  if (!close(a.vfov_deg, b.vfov_deg)) return "vfov_deg";
  if (a.camera_height_m.has_value() != b.camera_height_m.has_value()) return "camera_height_m";
  if (a.alpha_model.has_value() != b.alpha_model.has_value()) return "alpha_model";
  if (a.beta_model.has_value() != b.beta_model.has_value()) return "beta_model";
  if (a.calibration.has_value() != b.calibration.has_value()) return "calibration";
  if (a.alpha_poly.has_value() != b.alpha_poly.has_value()) return "alpha_poly";
  if (a.beta_poly.has_value() != b.beta_poly.has_value()) return "beta_poly";
  if (a.range_models.size() != b.range_models.size()) return "range_models";
  return {};
}

template <typename Frame>
std::string CheckFrames(const std::vector<Frame>& frames) {
  for (size_t i = 0; i < frames.size(); ++i) {
    if (frames[i].frame < 0) return "negative frame accepted";
    if (i > 0 && frames[i].frame <= frames[i - 1].frame) return "frames not increasing";
    for (const auto& o : frames[i].objects) {
      if (!Finite(o.bbox.x) || !Finite(o.bbox.y) || !Finite(o.bbox.w) || !Finite(o.bbox.h) ||
          o.bbox.w < 0 || o.bbox.h < 0)
        return "bad box accepted";
      for (double v : o.position_m)
        if (!Finite(v)) return "non-finite position accepted";
      for (double v : o.size_m)
        if (!Finite(v)) return "non-finite size accepted";
      if (!Finite(o.disparity_px)) return "non-finite disparity accepted";
    }
  }
  return {};
}

// Reads the bytes as a JSON-lines file with read(), checks what it accepted,
// writes it back and reads it again.
template <typename Frame, typename ReadFile, typename FromJson>
std::string FuzzJsonLines(const uint8_t* data, size_t size, const char* name, ReadFile read,
                          FromJson from_json) {
  // Each line on its own, in memory: the per-record parser must only ever
  // throw std::invalid_argument (or the JSON library's own parse errors,
  // which the file reader turns into line-numbered messages).
  {
    std::string text(reinterpret_cast<const char*>(data), size);
    std::istringstream lines(text);
    std::string line;
    while (std::getline(lines, line)) {
      const nlohmann::json j = nlohmann::json::parse(line, nullptr, /*allow_exceptions=*/false);
      if (j.is_discarded()) continue;
      try {
        (void)from_json(j);
      } catch (const std::invalid_argument&) {
      } catch (const nlohmann::json::exception&) {
        // The file reader turns these into "FILE:LINE: ..." lines too.
      }
    }
  }
  const std::string path = ScratchPath(name);
  WriteBytes(path, data, size);
  std::vector<Frame> frames;
  JsonLinesOptions options;
  options.max_line_bytes = 1 << 16;  // exercise the long-line refusal on small inputs
  try {
    frames = read(path, options);
  } catch (const std::runtime_error& e) {
    // Must name the file.
    if (std::string(e.what()).rfind(path, 0) != 0) return std::string("error without the file name: ") + e.what();
    return {};
  }
  if (std::string e = CheckFrames(frames); !e.empty()) return e;
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    for (const Frame& f : frames) WriteJsonLine(out, ToJson(f));
  }
  std::vector<Frame> again;
  try {
    again = read(path, JsonLinesOptions{});
  } catch (const std::exception& e) {
    return std::string("round trip refused: ") + e.what();
  }
  if (again.size() != frames.size()) return "round trip changed the frame count";
  for (size_t i = 0; i < frames.size(); ++i)
    if (again[i].frame != frames[i].frame || again[i].objects.size() != frames[i].objects.size())
      return "round trip changed frame " + std::to_string(frames[i].frame);
  return {};
}

}  // namespace

std::string FuzzRigFile(const uint8_t* data, size_t size) {
  const std::string path = ScratchPath("rig.yml");
  WriteBytes(path, data, size);
  Rig rig;
  try {
    rig = ReadRigFile(path);
  } catch (const std::runtime_error& e) {
    if (std::string(e.what()).rfind(path, 0) != 0)
      return std::string("error without the file name: ") + e.what();
    return {};
  }
  if (const std::string e = rig.Check(); !e.empty()) return "accepted a rig that fails Check(): " + e;
  const std::string copy = ScratchPath("rig-copy.yml");
  try {
    WriteRigFile(copy, rig);
    const Rig again = ReadRigFile(copy);
    if (const std::string e = SameRig(rig, again); !e.empty()) return "round trip changed " + e;
  } catch (const std::exception& e) {
    return std::string("round trip failed: ") + e.what();
  }
  return {};
}

std::string FuzzTruthLines(const uint8_t* data, size_t size) {
  return FuzzJsonLines<TruthFrame>(data, size, "truth.jsonl", ReadTruthFile, TruthFrameFromJson);
}

std::string FuzzDetectionLines(const uint8_t* data, size_t size) {
  return FuzzJsonLines<DetectionFrame>(data, size, "detections.jsonl", ReadDetectionsFile,
                                       DetectionFrameFromJson);
}

std::string FuzzImageSource(const uint8_t* data, size_t size) {
  ImageFileLimits limits;
  limits.max_image_side = 4096;
  limits.max_image_pixels = int64_t{1} << 22;  // 12 MiB as BGR: fast, and still large
  ImageHeader header;
  if (!CheckImageBytes(data, size, limits, header).empty()) return {};
  if (header.width < 1 || header.height < 1 || header.width > limits.max_image_side ||
      header.height > limits.max_image_side)
    return "header accepted with size " + std::to_string(header.width) + "x" +
           std::to_string(header.height);
  static cv::Mat image;  // reused across inputs, as a source reuses its frame
  if (!DecodeImageBytes(data, size, header, image).empty()) return {};
  if (image.type() != CV_8UC3) return "decoded to type " + cv::typeToString(image.type());
  if (image.cols != header.width || image.rows != header.height)
    return "decoded size differs from the header";
  return {};
}

std::string FuzzPipeline(const uint8_t* data, size_t size) {
  cv::Mat right, left;
  const bool encoded = size >= 3 && ((data[0] == 0x89 && data[1] == 'P') ||
                                     (data[0] == 0xFF && data[1] == 0xD8));
  int shift = 0;
  if (encoded) {
    ImageFileLimits limits;
    limits.max_image_side = 640;
    limits.max_image_pixels = 320 * 240;
    ImageHeader header;
    if (!CheckImageBytes(data, size, limits, header).empty()) return {};
    if (!DecodeImageBytes(data, size, header, right).empty()) return {};
    shift = static_cast<int>(size % 13);
  } else {
    if (size < 4) return {};
    const int width = 16 + data[0] % 145;   // 16 .. 160
    const int height = 16 + data[1] % 105;  // 16 .. 120
    shift = data[2] % 16;
    right.create(height, width, CV_8UC3);
    const uint8_t* pixels = data + 3;
    const size_t n = size - 3;
    size_t k = 0;
    for (int r = 0; r < height; ++r) {
      uint8_t* row = right.ptr<uint8_t>(r);
      for (int c = 0; c < width * 3; ++c) {
        row[c] = pixels[k];
        if (++k == n) k = 0;
      }
    }
  }
  // The left image sees the scene `shift` columns further right (positive
  // disparity, CONTRACT): left(c + shift) = right(c).
  left.create(right.size(), CV_8UC3);
  left.setTo(cv::Scalar::all(0));
  if (shift < right.cols)
    right(cv::Rect(0, 0, right.cols - shift, right.rows))
        .copyTo(left(cv::Rect(shift, 0, right.cols - shift, right.rows)));

  // One pipeline per frame size, as a run keeps one; bounded so that a long
  // fuzzing session does not collect them.
  static std::map<std::pair<int, int>, std::unique_ptr<RavenPipeline>> pipelines;
  const std::pair<int, int> key{right.cols, right.rows};
  auto it = pipelines.find(key);
  if (it == pipelines.end()) {
    if (pipelines.size() >= 32) pipelines.clear();
    Rig rig;
    rig.image_width = right.cols;
    rig.image_height = right.rows;
    std::unique_ptr<RavenPipeline> pipeline;
    try {
      pipeline = std::make_unique<RavenPipeline>(rig);
    } catch (const std::invalid_argument&) {
      return {};  // a size the rig or the pipeline refuses, clearly
    }
    it = pipelines.emplace(key, std::move(pipeline)).first;
  }
  static PipelineFrameResult result;
  it->second->Process(left, right, result);
  for (const Detection& d : result.detections) {
    if (!Finite(d.bbox.x) || !Finite(d.bbox.y) || !Finite(d.bbox.w) || !Finite(d.bbox.h))
      return "non-finite box";
    if (d.bbox.x < -0.5 || d.bbox.y < -0.5 || d.bbox.x + d.bbox.w > right.cols + 0.5 ||
        d.bbox.y + d.bbox.h > right.rows + 0.5)
      return "box outside the image";
    for (double v : d.position_m)
      if (!Finite(v)) return "non-finite position";
    for (double v : d.size_m)
      if (!Finite(v)) return "non-finite size";
    if (!Finite(d.disparity_px) || !Finite(d.score)) return "non-finite disparity or score";
  }
  return {};
}

}  // namespace raven::fuzz
