// rig.yml reading and writing with cv::FileStorage (CONTRACT.md "Stereo rig
// file"), and OpenCV stereo_calib's intrinsics.yml + extrinsics.yml pair.
#pragma once

#include <string>

#include "raven/core/rig.h"

namespace raven {

// Besides CONTRACT's keys, the optional extensions alpha_poly, beta_poly
// (opencv-matrix of polynomial coefficients, see PolynomialAngleModel) and
// range_models (N x 6 opencv-matrix, see RangeBandModel) are read and
// written.
//
// Reads and validates a rig file. Throws std::runtime_error with one line
// naming the file and the field at fault ("rig.yml: baseline_m: must be > 0,
// got -0.5"). Unknown keys are ignored (later issues may add keys).
Rig ReadRigFile(const std::string& path);

// Reads OpenCV stereo_calib's output: intrinsics.yml (M1 D1 M2 D2) and
// extrinsics.yml (R T, and R1 R2 P1 P2 Q which we recompute). image_size is
// taken from image_width/image_height when present in either file, else
// must be given (width, height > 0). hfov/vfov are derived from M2 and the
// baseline from |T|.
Rig ReadOpenCvStereoCalib(const std::string& intrinsics_path, const std::string& extrinsics_path,
                          int image_width = 0, int image_height = 0);

// Writes rig.yml (%YAML:1.0) atomically. Throws std::invalid_argument when
// rig.Check() fails, std::runtime_error on I/O failure.
void WriteRigFile(const std::string& path, const Rig& rig);

}  // namespace raven
