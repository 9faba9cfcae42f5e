// Two image folders as a stereo source: CONTRACT.md's sequence folder
// (DIR/left, DIR/right) and `raven run --left DIR --right DIR`.
//
// Listing: the regular files of each folder (not recursive) named *.png,
// *.jpg or *.jpeg, extension case-insensitive. Pairing: by identical file
// name without extension (left/000012.png pairs with right/000012.png or
// right/000012.jpg), never by position, so one missing file cannot shift
// every later pair onto the wrong partner. The pair indices are the
// positions in the merged list of names, sorted bytewise (zero-padded
// numbers sort in frame order); FrameCount() is the length of that list.
//
// Per pair, before any pixel is decoded: a name present on one side only,
// or twice on one side (000012.png and 000012.jpg), is skipped with a reason
// naming the file(s); each file's size in bytes is checked against
// max_file_bytes, its PNG IHDR or JPEG SOFn header is parsed (see
// image_header.h) and its declared size checked against max_image_side /
// max_image_pixels, its end marker required (a truncated JPEG would
// otherwise decode silently, padded with grey), and the two declared sizes
// compared with each other and with options.expected_size. Then both files
// are decoded with cv::imdecode, and a decoder failure skips the pair.
//
// Conversion to 8-bit BGR (cv::IMREAD_COLOR): greyscale is replicated into
// the three planes, palette images are expanded, 16-bit samples keep their
// high byte (v >> 8), an alpha channel is dropped (not composited), CMYK
// JPEG is converted. EXIF orientation is ignored: the pixels are used as
// the sensor stored them, which is what the rig geometry refers to.
//
// Limits: corruption inside JPEG entropy-coded data is concealed by libjpeg
// (a warning on stderr, a damaged but decodable image) and cannot be
// detected through cv::imdecode.
#pragma once

#include <memory>
#include <string>

#include "raven/source/stereo_source.h"

namespace raven {

// Opens left_dir and right_dir. description is what Describe() returns
// (empty: "image folders LEFT + RIGHT (N names)"). Throws
// std::invalid_argument for bad options; std::runtime_error naming the
// folder when one does not exist, is not a folder, cannot be listed or
// holds no image files.
std::unique_ptr<StereoSource> OpenImageFolderPair(const std::string& left_dir,
                                                  const std::string& right_dir,
                                                  const SourceOptions& options,
                                                  const std::string& description = {});

}  // namespace raven
