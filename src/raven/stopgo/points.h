// A corresponded feature located in the world: the unit that Stop&Go's data
// validation (A.4) filters and its clustering (A.5) groups.
#pragma once

#include <cstdint>

namespace raven::stopgo {

struct FeaturePoint {
  int16_t column = 0;        // right-image column of the feature (reference image), pixels
  int16_t row = 0;           // right-image row, pixels
  int16_t disparity_px = 0;  // integer disparity of its match (A.3), pixels of the matched images
  // Thesis frame (Figure 1.1: right camera origin, x right, y up, z forward), metres.
  float x_m = 0, y_m = 0, z_m = 0;
};

}  // namespace raven::stopgo
