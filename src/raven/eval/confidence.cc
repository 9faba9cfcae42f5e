#include "raven/eval/confidence.h"

#include <stdexcept>
#include <string>

namespace raven::eval {

std::vector<double> WindowConfidence(const std::vector<int64_t>& present_frames,
                                     const std::vector<bool>& detected, int half_width) {
  if (present_frames.size() != detected.size())
    throw std::invalid_argument("WindowConfidence: " + std::to_string(present_frames.size()) +
                                " frames but " + std::to_string(detected.size()) + " flags");
  if (half_width < 0)
    throw std::invalid_argument("WindowConfidence: half_width must be >= 0, got " +
                                std::to_string(half_width));
  for (size_t i = 1; i < present_frames.size(); ++i)
    if (present_frames[i] <= present_frames[i - 1])
      throw std::invalid_argument("WindowConfidence: frame " + std::to_string(present_frames[i]) +
                                  " does not follow frame " + std::to_string(present_frames[i - 1]));

  const size_t n = present_frames.size();
  // prefix[i] = detections among the first i present frames, so that any
  // window [lo, hi) of present frames is counted in O(1).
  std::vector<size_t> prefix(n + 1, 0);
  for (size_t i = 0; i < n; ++i) prefix[i + 1] = prefix[i] + (detected[i] ? 1 : 0);

  std::vector<double> confidence(n);
  size_t lo = 0, hi = 0;  // the present frames g with f - h <= g <= f + h are [lo, hi)
  for (size_t i = 0; i < n; ++i) {
    const int64_t f = present_frames[i];
    while (present_frames[lo] < f - half_width) ++lo;
    if (hi < i + 1) hi = i + 1;
    while (hi < n && present_frames[hi] <= f + half_width) ++hi;
    confidence[i] = static_cast<double>(prefix[hi] - prefix[lo]) / static_cast<double>(hi - lo);
  }
  return confidence;
}

}  // namespace raven::eval
