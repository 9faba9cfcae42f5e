// Bad inputs made on purpose, shared by the robustness tests: crafted image
// headers (a few bytes that declare an enormous image), truncated and
// garbage files, images of awkward types.
#pragma once

#include <array>
#include <cstdint>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

namespace raven::testing {

inline uint32_t Crc32(const uint8_t* data, size_t size) {
  uint32_t crc = 0xFFFFFFFFu;
  for (size_t i = 0; i < size; ++i) {
    crc ^= data[i];
    for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
  }
  return crc ^ 0xFFFFFFFFu;
}

inline void PutBigEndian32(std::vector<uint8_t>& out, uint32_t v) {
  for (int shift = 24; shift >= 0; shift -= 8) out.push_back(static_cast<uint8_t>(v >> shift));
}

inline void PutPngChunk(std::vector<uint8_t>& out, const char* type, const std::vector<uint8_t>& body) {
  PutBigEndian32(out, static_cast<uint32_t>(body.size()));
  std::vector<uint8_t> typed(type, type + 4);
  typed.insert(typed.end(), body.begin(), body.end());
  out.insert(out.end(), typed.begin(), typed.end());
  PutBigEndian32(out, Crc32(typed.data(), typed.size()));
}

// A complete, well-formed PNG container (signature, IHDR with valid CRC, a
// tiny IDAT, IEND) whose header declares width x height: what an attacker
// sends to make a decoder allocate width * height * 3 bytes.
inline std::vector<uint8_t> PngDeclaring(uint32_t width, uint32_t height) {
  std::vector<uint8_t> png = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  std::vector<uint8_t> ihdr;
  PutBigEndian32(ihdr, width);
  PutBigEndian32(ihdr, height);
  ihdr.insert(ihdr.end(), {8, 2, 0, 0, 0});  // 8-bit RGB, deflate, no filter, no interlace
  PutPngChunk(png, "IHDR", ihdr);
  PutPngChunk(png, "IDAT", {0x78, 0x9C, 0x03, 0x00, 0x00, 0x00, 0x00, 0x01});
  PutPngChunk(png, "IEND", {});
  return png;
}

// A JPEG container whose frame header declares width x height (up to
// 65535), with a scan and the end marker.
inline std::vector<uint8_t> JpegDeclaring(uint16_t width, uint16_t height) {
  std::vector<uint8_t> j = {0xFF, 0xD8};
  // SOF0: length 17, precision 8, height, width, 3 components.
  j.insert(j.end(), {0xFF, 0xC0, 0x00, 0x11, 0x08, static_cast<uint8_t>(height >> 8),
                     static_cast<uint8_t>(height), static_cast<uint8_t>(width >> 8),
                     static_cast<uint8_t>(width), 0x03, 0x01, 0x11, 0x00, 0x02, 0x11, 0x01,
                     0x03, 0x11, 0x01});
  // SOS: length 12, 3 components, then a few entropy-coded bytes and EOI.
  j.insert(j.end(), {0xFF, 0xDA, 0x00, 0x0C, 0x03, 0x01, 0x00, 0x02, 0x11, 0x03, 0x11, 0x00,
                     0x3F, 0x00, 0x12, 0x34, 0x56, 0xFF, 0xD9});
  return j;
}

inline std::vector<uint8_t> Encode(const cv::Mat& image, const std::string& ext) {
  std::vector<uint8_t> bytes;
  if (!cv::imencode(ext, image, bytes)) throw std::runtime_error("cannot encode test image");
  return bytes;
}

inline void WriteBytes(const std::string& path, const std::vector<uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

inline void WriteText(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
}

inline std::vector<uint8_t> ReadBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<uint8_t>(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// A textured colour image (so that the pipeline finds features in it).
inline cv::Mat TexturedImage(int width, int height, int type = CV_8UC3, uint64_t seed = 1) {
  cv::Mat image(height, width, type);
  cv::RNG rng(seed);
  rng.fill(image, cv::RNG::UNIFORM, 0, type == CV_16UC1 || type == CV_16UC3 ? 65536 : 256);
  return image;
}

// A rig.yml for a 160x120 rig with the given extra or replacing lines:
// each of `lines` replaces the line of the same key, or is appended.
inline std::string RigText(const std::vector<std::string>& lines = {},
                           const std::vector<std::string>& drop = {}) {
  std::vector<std::pair<std::string, std::string>> fields = {
      {"image_width", "image_width: 160"}, {"image_height", "image_height: 120"},
      {"baseline_m", "baseline_m: 0.5"},   {"hfov_deg", "hfov_deg: 57."},
      {"vfov_deg", "vfov_deg: 41."}};
  for (const std::string& line : lines) {
    const std::string key = line.substr(0, line.find(':'));
    bool replaced = false;
    for (auto& [k, v] : fields)
      if (k == key) v = line, replaced = true;
    if (!replaced) fields.emplace_back(key, line);
  }
  std::string text = "%YAML:1.0\n---\n";
  for (const auto& [k, v] : fields) {
    bool dropped = false;
    for (const std::string& d : drop) dropped = dropped || d == k;
    if (!dropped) text += v + "\n";
  }
  return text;
}

// An opencv-matrix rig.yml entry.
inline std::string MatrixLine(const std::string& key, int rows, int cols, const std::string& data) {
  return key + ": !!opencv-matrix\n   rows: " + std::to_string(rows) + "\n   cols: " +
         std::to_string(cols) + "\n   dt: d\n   data: [ " + data + " ]";
}

// A plausible OpenCV calibration for the 160x120 rig, one matrix replaced.
inline std::vector<std::string> CalibrationLines(const std::string& replace_key = {},
                                                 const std::string& replacement = {}) {
  std::vector<std::string> lines = {
      MatrixLine("M1", 3, 3, "147., 0., 79.5, 0., 147., 59.5, 0., 0., 1."),
      MatrixLine("D1", 1, 5, "0., 0., 0., 0., 0."),
      MatrixLine("M2", 3, 3, "147., 0., 79.5, 0., 147., 59.5, 0., 0., 1."),
      MatrixLine("D2", 1, 5, "0., 0., 0., 0., 0."),
      MatrixLine("R", 3, 3, "1., 0., 0., 0., 1., 0., 0., 0., 1."),
      MatrixLine("T", 3, 1, "-0.5, 0., 0.")};
  for (std::string& line : lines)
    if (!replace_key.empty() && line.rfind(replace_key + ":", 0) == 0) line = replacement;
  return lines;
}

}  // namespace raven::testing
