// Confidence in detection, thesis 4.4: "the portion of frames in some
// symmetric interval surrounding the current frame which have both the target
// of interest properly selected in the right image frame and the target
// window correctly corresponded to the left image frame".
#pragma once

#include <cstdint>
#include <vector>

namespace raven::eval {

// present_frames: the truth frame numbers in which one target is present,
// strictly increasing. detected[i]: whether it was detected in
// present_frames[i]. Returns, for each present frame f, the number of present
// frames g with |g - f| <= half_width in which it was detected divided by the
// number of present frames g with |g - f| <= half_width (never 0: f itself).
// The window is over frame numbers, so frames in which the target is absent
// from the truth (hidden, out of view) neither help nor hurt, and at the ends
// of the sequence the window is simply shorter. O(n) with two pointers.
// Throws std::invalid_argument when the sizes differ, the frames are not
// strictly increasing or half_width < 0.
std::vector<double> WindowConfidence(const std::vector<int64_t>& present_frames,
                                     const std::vector<bool>& detected, int half_width);

}  // namespace raven::eval
