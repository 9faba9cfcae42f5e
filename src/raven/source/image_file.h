// One image file's bytes to an 8-bit BGR image, refusing what must not be
// decoded: the checks and the decode every image-reading path shares (the
// image-folder source, `raven register`, the fuzzers). Nothing is decoded
// before the header has been parsed and its declared size checked against
// the limits, so a few crafted bytes declaring 100000 x 100000 cannot make
// the decoder allocate gigabytes (see image_header.h for what is parsed).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "raven/source/image_header.h"

namespace raven {

// The limits an image file must satisfy before it is decoded.
struct ImageFileLimits {
  // A side longer than this is refused, pixels. 16384 is well above any
  // camera the pipeline is meant for.
  int max_image_side = 16384;
  // width x height above this is refused: 64 Mi pixels (2^26), 192 MiB as BGR.
  int64_t max_image_pixels = int64_t{1} << 26;
  // Files larger than this are refused before being read, bytes (1 GiB is
  // far above a 64 Mpx PNG of real content).
  int64_t max_file_bytes = int64_t{1} << 30;

  // Empty when usable; otherwise a message naming the bad field.
  std::string Check() const;
};

// Reads a whole file into bytes (buffer reused), refusing files over
// limits.max_file_bytes before reading. Returns empty, or the error without
// the path ("cannot be read: No such file or directory").
std::string ReadImageFileBytes(const std::string& path, const ImageFileLimits& limits,
                               std::vector<uint8_t>& bytes);

// Parses the header of an encoded image into header and checks it: a PNG or
// JPEG, its declared size within the limits, its end marker present (a
// truncated JPEG would otherwise decode silently, padded with grey). Pure,
// never throws, decodes nothing. Returns empty, or the error ("PNG header
// declares 100000x100000, over max_image_side 16384 (refused before
// decoding)").
std::string CheckImageBytes(const uint8_t* data, size_t size, const ImageFileLimits& limits,
                            ImageHeader& header);

// Decodes bytes whose header CheckImageBytes accepted into image, CV_8UC3
// BGR (cv::IMREAD_COLOR: grey replicated, palette expanded, 16-bit samples
// keep their high byte, alpha dropped, CMYK converted; EXIF orientation
// ignored), reusing image's buffer when the size is unchanged. Never throws:
// returns empty, or the error ("truncated or corrupt PNG (decoder failed)").
// The decoded size must equal the declared one.
std::string DecodeImageBytes(const uint8_t* data, size_t size, const ImageHeader& header,
                             cv::Mat& image);

// ReadImageFileBytes + CheckImageBytes + DecodeImageBytes for one file, for
// callers that read single images. Throws std::runtime_error with one line
// naming the file ("left.png: truncated PNG (no IEND chunk at the end)").
cv::Mat ReadImageFileChecked(const std::string& path, const ImageFileLimits& limits = {});

}  // namespace raven
