#include "raven/dense/pfm.h"

#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "raven/io/atomic_file.h"

namespace raven::dense {
namespace {

uint32_t ByteSwap(uint32_t v) {
  return (v >> 24) | ((v >> 8) & 0x0000ff00u) | ((v << 8) & 0x00ff0000u) | (v << 24);
}

// One whitespace-delimited header token (PFM headers are newline separated,
// but readers in the wild accept any whitespace).
std::string Token(std::istream& in) {
  std::string t;
  in >> t;
  return t;
}

}  // namespace

void WritePfm(const std::filesystem::path& path, const cv::Mat& map) {
  if (map.empty() || (map.type() != CV_32FC1 && map.type() != CV_32FC3))
    throw std::invalid_argument(path.string() + ": PFM needs a non-empty CV_32FC1 or CV_32FC3 map");
  const int channels = map.channels();
  AtomicFile file(path, std::ios::binary);
  std::ofstream& out = file.stream();
  out << (channels == 1 ? "Pf" : "PF") << "\n" << map.cols << " " << map.rows << "\n-1.0\n";
  const size_t row_floats = static_cast<size_t>(map.cols) * channels;
  std::vector<uint32_t> row(row_floats);
  for (int y = map.rows - 1; y >= 0; --y) {
    std::memcpy(row.data(), map.ptr<float>(y), row_floats * sizeof(float));
    if constexpr (std::endian::native == std::endian::big)
      for (uint32_t& v : row) v = ByteSwap(v);
    out.write(reinterpret_cast<const char*>(row.data()), static_cast<std::streamsize>(row_floats * sizeof(float)));
  }
  file.Commit();
}

cv::Mat ReadPfm(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path.string() + ": cannot open");
  const std::string magic = Token(in);
  if (magic != "Pf" && magic != "PF")
    throw std::runtime_error(path.string() + ": not a PFM file (header '" + magic.substr(0, 16) + "')");
  const int channels = magic == "Pf" ? 1 : 3;
  long width = 0, height = 0;
  double scale = 0;
  try {
    width = std::stol(Token(in));
    height = std::stol(Token(in));
    scale = std::stod(Token(in));
  } catch (const std::exception&) {
    throw std::runtime_error(path.string() + ": bad PFM header (width height scale)");
  }
  if (width < 1 || height < 1 || width > 1 << 16 || height > 1 << 16)
    throw std::runtime_error(path.string() + ": bad PFM size " + std::to_string(width) + "x" + std::to_string(height));
  if (scale == 0 || !std::isfinite(scale)) throw std::runtime_error(path.string() + ": bad PFM scale");
  in.get();  // the single whitespace byte that ends the header
  const bool little = scale < 0;
  const bool swap = little != (std::endian::native == std::endian::little);
  cv::Mat map(static_cast<int>(height), static_cast<int>(width), channels == 1 ? CV_32FC1 : CV_32FC3);
  const size_t row_floats = static_cast<size_t>(width) * channels;
  for (int y = map.rows - 1; y >= 0; --y) {
    char* row = reinterpret_cast<char*>(map.ptr<float>(y));
    in.read(row, static_cast<std::streamsize>(row_floats * sizeof(float)));
    if (static_cast<size_t>(in.gcount()) != row_floats * sizeof(float))
      throw std::runtime_error(path.string() + ": truncated PFM data (" + std::to_string(map.rows - 1 - y) + " of " +
                               std::to_string(map.rows) + " rows)");
    if (swap) {
      uint32_t* v = reinterpret_cast<uint32_t*>(row);
      for (size_t i = 0; i < row_floats; ++i) v[i] = ByteSwap(v[i]);
    }
  }
  return map;
}

}  // namespace raven::dense
