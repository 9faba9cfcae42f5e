#include "raven/source/image_file.h"

#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <system_error>

#include <opencv2/imgcodecs.hpp>

namespace raven {
namespace {

std::string SizeText(int64_t width, int64_t height) {
  return std::to_string(width) + "x" + std::to_string(height);
}

}  // namespace

std::string ImageFileLimits::Check() const {
  if (max_image_side < 1) return "max_image_side: must be >= 1, got " + std::to_string(max_image_side);
  if (max_image_pixels < 1)
    return "max_image_pixels: must be >= 1, got " + std::to_string(max_image_pixels);
  if (max_file_bytes < 1) return "max_file_bytes: must be >= 1, got " + std::to_string(max_file_bytes);
  return {};
}

std::string ReadImageFileBytes(const std::string& path, const ImageFileLimits& limits,
                               std::vector<uint8_t>& bytes) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (ec || !fs::exists(status)) return "no such file";
  if (!fs::is_regular_file(status)) return "not a regular file";
  const uintmax_t size = fs::file_size(path, ec);
  if (ec) return "cannot be read: " + ec.message();
  if (size > static_cast<uintmax_t>(limits.max_file_bytes))
    return "file is " + std::to_string(size) + " bytes, over max_file_bytes " +
           std::to_string(limits.max_file_bytes);
  bytes.resize(static_cast<size_t>(size));
  std::FILE* file = std::fopen(path.c_str(), "rb");
  if (file == nullptr) return "cannot be opened (permission denied?)";
  const size_t got = bytes.empty() ? 0 : std::fread(bytes.data(), 1, bytes.size(), file);
  const bool read_error = std::ferror(file) != 0;
  std::fclose(file);
  if (read_error) return "read error";
  // The file may have shrunk since file_size(): what was read is the file.
  bytes.resize(got);
  return {};
}

std::string CheckImageBytes(const uint8_t* data, size_t size, const ImageFileLimits& limits,
                            ImageHeader& header) {
  header = ParseImageHeader(data, size);
  const ImageHeader& h = header;
  if (!h.error.empty()) return h.error;
  const std::string format = ToString(h.format);
  if (h.width > limits.max_image_side || h.height > limits.max_image_side)
    return format + " header declares " + SizeText(h.width, h.height) + ", over max_image_side " +
           std::to_string(limits.max_image_side) + " (refused before decoding)";
  // Both sides are at most 2^31 - 1 (PNG) or 65535 (JPEG): no overflow.
  if (h.width * h.height > limits.max_image_pixels)
    return format + " header declares " + SizeText(h.width, h.height) + " = " +
           std::to_string(h.width * h.height) + " pixels, over max_image_pixels " +
           std::to_string(limits.max_image_pixels) + " (refused before decoding)";
  if (!h.has_end_marker)
    return h.format == ImageFormat::kPng ? "truncated PNG (no IEND chunk at the end)"
                                         : "truncated JPEG (no end-of-image marker)";
  return {};
}

std::string DecodeImageBytes(const uint8_t* data, size_t size, const ImageHeader& header,
                             cv::Mat& image) {
  const std::string format = ToString(header.format);
  if (size == 0 || size > static_cast<size_t>(INT32_MAX)) return format + ": invalid byte count";
  // imdecode only reads the buffer; the Mat header needs a non-const pointer.
  const cv::Mat encoded(1, static_cast<int>(size), CV_8UC1, const_cast<uint8_t*>(data));
  try {
    // Decoding into image reuses its buffer when the size is unchanged.
    cv::imdecode(encoded, cv::IMREAD_COLOR | cv::IMREAD_IGNORE_ORIENTATION, &image);
  } catch (const cv::Exception& e) {
    image.release();
    return "corrupt " + format + " (decoder error: " + e.msg + ")";
  } catch (const std::exception& e) {
    image.release();
    return "corrupt " + format + " (decoder error: " + e.what() + ")";
  }
  if (image.empty()) return "truncated or corrupt " + format + " (decoder failed)";
  if (image.type() != CV_8UC3)
    return format + " decoded to unexpected type " + cv::typeToString(image.type());
  if (image.cols != header.width || image.rows != header.height)
    return format + " decoded to " + SizeText(image.cols, image.rows) +
           " but its header declares " + SizeText(header.width, header.height);
  return {};
}

cv::Mat ReadImageFileChecked(const std::string& path, const ImageFileLimits& limits) {
  if (const std::string e = limits.Check(); !e.empty())
    throw std::invalid_argument("image file limits: " + e);
  std::vector<uint8_t> bytes;
  std::string error = ReadImageFileBytes(path, limits, bytes);
  ImageHeader header;
  if (error.empty()) error = CheckImageBytes(bytes.data(), bytes.size(), limits, header);
  cv::Mat image;
  if (error.empty()) error = DecodeImageBytes(bytes.data(), bytes.size(), header, image);
  if (!error.empty()) throw std::runtime_error(path + ": " + error);
  return image;
}

}  // namespace raven
