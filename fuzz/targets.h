// The fuzz targets of issue 10, as plain functions: each takes arbitrary
// bytes, drives one input path of RavenVision with them and checks the
// invariants that must hold whatever the bytes are. The libFuzzer entry
// points (fuzz_*.cc, built with -DRAVEN_FUZZ=ON and clang) call them, and
// so does the regression replay of the test suite
// (tests/raven/robustness/fuzz_replay_test.cc), which runs every seed and
// every past finding (fuzz/corpus/<target>/, fuzz/regressions/<target>/)
// with the ordinary compiler.
//
// Refusing the input with the documented exception (std::runtime_error or
// std::invalid_argument naming the file and the field) is a correct
// outcome. A crash, a sanitizer report, any other exception escaping (a
// cv::Exception or nlohmann::json exception would reach the user as a line
// without the file name), or a broken invariant is a finding.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace raven::fuzz {

// Each returns empty, or the invariant the input broke.

// The bytes as a rig.yml through ReadRigFile; an accepted rig must pass
// Rig::Check() and survive WriteRigFile + ReadRigFile unchanged.
std::string FuzzRigFile(const uint8_t* data, size_t size);

// The bytes as truth.jsonl through ReadTruthFile (and each line through
// TruthFrameFromJson); accepted frames must be strictly increasing, finite,
// and round-trip through ToJson + WriteJsonLine + ReadTruthFile.
std::string FuzzTruthLines(const uint8_t* data, size_t size);

// The same for detections (ReadDetectionsFile, DetectionFrameFromJson).
std::string FuzzDetectionLines(const uint8_t* data, size_t size);

// The bytes as one image file through the path the image sources use
// (CheckImageBytes + DecodeImageBytes, raven/source/image_file.h): accepted
// images are CV_8UC3 of the declared size within the limits.
std::string FuzzImageSource(const uint8_t* data, size_t size);

// The bytes as a stereo frame through the RavenVision pipeline: a PNG/JPEG
// is decoded through the source path and paired with a shifted copy of
// itself; any other bytes give the size (first two bytes), the shift (third)
// and the pixels (the rest, cycled). Every detection must be finite and its
// box inside the image.
std::string FuzzPipeline(const uint8_t* data, size_t size);

}  // namespace raven::fuzz
