// Reading an image file's declared size from its header, before any pixel
// is decoded: the PNG IHDR chunk and the JPEG SOFn segment. The image-folder
// source uses it to refuse absurd sizes (a few crafted bytes can declare
// 100000 x 100000) and pairs of mismatched sizes without paying for a
// decode, and to recognise truncated files that libjpeg would otherwise
// silently pad with grey.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace raven {

enum class ImageFormat { kUnknown, kPng, kJpeg };

const char* ToString(ImageFormat format);

struct ImageHeader {
  ImageFormat format = ImageFormat::kUnknown;
  int64_t width = 0;   // declared width, pixels (> 0 when error is empty)
  int64_t height = 0;  // declared height, pixels (> 0 when error is empty)
  // Declared samples per pixel: PNG 1 (grey), 2 (grey + alpha), 3 (RGB or
  // palette), 4 (RGBA); JPEG the number of frame components (1, 3 or 4).
  int channels = 0;
  int bit_depth = 0;  // bits per sample: PNG 1, 2, 4, 8 or 16; JPEG 8 or 12
  // Whether the file's end marker is there: the PNG IEND chunk, the JPEG EOI
  // marker after the first scan. False means the file was cut short.
  bool has_end_marker = false;
  // Empty when the header parsed; otherwise what is wrong with it
  // ("PNG: IHDR chunk missing", "JPEG: file ends inside a marker segment").
  std::string error;
};

// Parses the header of a PNG or JPEG file held in memory (data may be null
// when size is 0). Pure: never throws, never decodes pixels. Bytes are only
// read within [data, data + size).
ImageHeader ParseImageHeader(const uint8_t* data, size_t size);

}  // namespace raven
