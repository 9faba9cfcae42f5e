// Shared by the fast and the reference extraction (not installed API):
// argument checks and the common output bookkeeping.
#pragma once

#include <opencv2/core.hpp>

#include "raven/features/contrast_features.h"

namespace raven::contrast_internal {

// Throws std::invalid_argument naming `function` when options fail Check().
void CheckOptionsOrThrow(const ContrastOptions& options, const char* function);
// Throws std::invalid_argument unless image is non-empty of `type`, and
// when it is out.classes itself (create() would free the input).
void CheckImageOrThrow(const cv::Mat& image, int type, const FeatureSet& out, const char* function);

// Sizes out.classes to `size` (kept when already CV_8UC1 of that size),
// clears out.points and, the first time for this size, reserves room for
// 1/8 of the pixels so that a typical frame does not grow the vector.
void PrepareFeatureSet(const cv::Size& size, FeatureSet& out);

// Sets the outermost rows and columns of out.classes to kNoFeature: they
// have no four neighbours.
void ClearBorder(FeatureSet& out);

// Fills the statistics from out (and the histogram when requested).
ContrastResult MakeResult(const FeatureSet& out, const ContrastOptions& options);

}  // namespace raven::contrast_internal
