#include "raven/source/image_header.h"

#include <array>
#include <cstring>

namespace raven {
namespace {

constexpr std::array<uint8_t, 8> kPngSignature = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};

uint32_t BigEndian32(const uint8_t* p) {
  return (uint32_t{p[0]} << 24) | (uint32_t{p[1]} << 16) | (uint32_t{p[2]} << 8) | uint32_t{p[3]};
}

uint32_t BigEndian16(const uint8_t* p) { return (uint32_t{p[0]} << 8) | uint32_t{p[1]}; }

ImageHeader Fail(ImageHeader header, std::string error) {
  header.error = std::move(error);
  return header;
}

// PNG (ISO/IEC 15948): the 8-byte signature, then the IHDR chunk, which
// must come first: length 13, "IHDR", width, height (4 bytes each, big
// endian, 1 .. 2^31-1), bit depth, colour type, ...
ImageHeader ParsePng(const uint8_t* data, size_t size) {
  ImageHeader h;
  h.format = ImageFormat::kPng;
  constexpr size_t kIhdrEnd = 8 + 4 + 4 + 13;  // signature, length, type, data (CRC after)
  if (size < kIhdrEnd) return Fail(h, "PNG: file ends inside the IHDR chunk (truncated)");
  if (BigEndian32(data + 8) != 13 || std::memcmp(data + 12, "IHDR", 4) != 0)
    return Fail(h, "PNG: IHDR chunk missing");
  const uint32_t width = BigEndian32(data + 16);
  const uint32_t height = BigEndian32(data + 20);
  if (width == 0 || height == 0 || width > 0x7FFFFFFFu || height > 0x7FFFFFFFu)
    return Fail(h, "PNG: invalid size " + std::to_string(width) + "x" + std::to_string(height));
  h.width = width;
  h.height = height;
  h.bit_depth = data[24];
  switch (data[25]) {
    case 0: h.channels = 1; break;  // greyscale
    case 2: h.channels = 3; break;  // RGB
    case 3: h.channels = 3; break;  // palette, expands to RGB
    case 4: h.channels = 2; break;  // greyscale + alpha
    case 6: h.channels = 4; break;  // RGBA
    default: return Fail(h, "PNG: invalid colour type " + std::to_string(data[25]));
  }
  // The file ends with the IEND chunk: a zero length and the type "IEND"
  // (then its CRC). Search from the end so that trailing bytes some tools
  // append are tolerated; the 4 zero bytes make a chance match inside
  // compressed data practically impossible.
  static constexpr uint8_t kIend[8] = {0, 0, 0, 0, 'I', 'E', 'N', 'D'};
  for (size_t pos = size >= 8 ? size - 8 : 0; pos >= kIhdrEnd; --pos) {
    if (std::memcmp(data + pos, kIend, sizeof(kIend)) == 0) {
      h.has_end_marker = true;
      break;
    }
  }
  return h;
}

// SOFn markers carry the frame size: C0..CF except C4 (DHT), C8 (JPG
// extension) and CC (DAC).
bool IsStartOfFrame(uint8_t marker) {
  return marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC;
}

// JPEG (ITU T.81 B.2): SOI, then marker segments (0xFF, marker, 2-byte
// big-endian length that counts itself) up to the first SOS; the frame
// header SOFn holds precision, height, width and the component count. After
// the entropy-coded data the file ends with EOI. Inside entropy-coded data
// 0xFF is always followed by 0x00 or an RSTn marker, so an FF D9 found after
// the first scan header is the EOI.
ImageHeader ParseJpeg(const uint8_t* data, size_t size) {
  ImageHeader h;
  h.format = ImageFormat::kJpeg;
  size_t pos = 2;  // after SOI
  bool have_frame = false;
  size_t scan_start = 0;
  while (scan_start == 0) {
    if (pos >= size) return Fail(h, "JPEG: file ends before the first scan (truncated)");
    if (data[pos] != 0xFF) return Fail(h, "JPEG: marker expected at byte " + std::to_string(pos));
    while (pos < size && data[pos] == 0xFF) ++pos;  // fill bytes
    if (pos >= size) return Fail(h, "JPEG: file ends inside a marker (truncated)");
    const uint8_t marker = data[pos++];
    if (marker == 0xD8 || marker == 0x01 || (marker >= 0xD0 && marker <= 0xD7)) continue;
    if (marker == 0xD9) return Fail(h, "JPEG: end of image before any scan");
    if (marker == 0x00) return Fail(h, "JPEG: invalid marker 0xFF00 in the header");
    if (size - pos < 2) return Fail(h, "JPEG: file ends inside a marker segment (truncated)");
    const uint32_t length = BigEndian16(data + pos);
    if (length < 2) return Fail(h, "JPEG: invalid segment length at byte " + std::to_string(pos));
    if (size - pos < length)
      return Fail(h, "JPEG: file ends inside a marker segment (truncated)");
    if (IsStartOfFrame(marker) && !have_frame) {
      if (length < 8) return Fail(h, "JPEG: frame header too short");
      h.bit_depth = data[pos + 2];
      h.height = BigEndian16(data + pos + 3);
      h.width = BigEndian16(data + pos + 5);
      h.channels = data[pos + 7];
      have_frame = true;
    } else if (marker == 0xDA) {
      scan_start = pos + length;
    }
    pos += length;
  }
  if (!have_frame) return Fail(h, "JPEG: no frame header (SOFn) before the first scan");
  // Height 0 means "given later by a DNL marker": legal but so rare that we
  // do not follow it; width 0 is invalid.
  if (h.width == 0 || h.height == 0)
    return Fail(h, "JPEG: frame header gives size " + std::to_string(h.width) + "x" +
                       std::to_string(h.height) + " (DNL-defined heights are not supported)");
  if (h.channels != 1 && h.channels != 3 && h.channels != 4)
    return Fail(h, "JPEG: unsupported component count " + std::to_string(h.channels));
  for (size_t p = size - 1; p > scan_start; --p) {
    if (data[p - 1] == 0xFF && data[p] == 0xD9) {
      h.has_end_marker = true;
      break;
    }
  }
  return h;
}

}  // namespace

const char* ToString(ImageFormat format) {
  switch (format) {
    case ImageFormat::kPng: return "PNG";
    case ImageFormat::kJpeg: return "JPEG";
    case ImageFormat::kUnknown: break;
  }
  return "unknown";
}

ImageHeader ParseImageHeader(const uint8_t* data, size_t size) {
  if (data != nullptr && size >= kPngSignature.size() &&
      std::memcmp(data, kPngSignature.data(), kPngSignature.size()) == 0)
    return ParsePng(data, size);
  if (data != nullptr && size >= 3 && data[0] == 0xFF && data[1] == 0xD8 && data[2] == 0xFF)
    return ParseJpeg(data, size);
  ImageHeader h;
  h.error = size == 0 ? "empty file" : "neither a PNG nor a JPEG file";
  return h;
}

}  // namespace raven
